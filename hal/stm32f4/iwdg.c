/** @file iwdg.c @brief Independent watchdog (see iwdg.h). */
#include "iwdg.h"

#include "hal_stm32f4.h"

hal_status_t iwdg_start(uint32_t timeout_ms)
{
    if ((timeout_ms < 1U) || (timeout_ms > 4095U)) {
        hal_set_error("watchdog: time-out must be 1..4095 ms");
        return HAL_ERR_ARG;
    }
    DBGMCU_APB1_FZ |= DBGMCU_APB1_FZ_IWDG_STOP;
    IWDG->KR = IWDG_KEY_START; /* also starts the LSI */
    IWDG->KR = IWDG_KEY_UNLOCK;
    IWDG->PR = 3U;             /* LSI / 32: 1 count per ms */
    IWDG->RLR = timeout_ms;
    const hal_status_t st = hal_wait_bits_us(&IWDG->SR, IWDG_SR_PVU | IWDG_SR_RVU, 0U, 10000U);
    IWDG->KR = IWDG_KEY_FEED;
    if (st != HAL_OK) {
        hal_set_error("watchdog: prescaler/reload update not confirmed (IWDG_SR) in 10 ms");
    }
    return st;
}

void iwdg_feed(void)
{
    IWDG->KR = IWDG_KEY_FEED;
}

bool iwdg_caused_last_reset(void)
{
    const bool wd = (RCC->CSR & RCC_CSR_IWDGRSTF) != 0U;
    RCC->CSR |= RCC_CSR_RMVF;
    return wd;
}
