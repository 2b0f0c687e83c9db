/** @file clock.c @brief Clock tree to 168 MHz from the HSE (see clock.h). */
#include "clock.h"

#include "board.h"
#include "hal_stm32f4.h"
#include "stm32f4.h"

#define PLL_M (BOARD_HSE_HZ / 1000000U) /* 1 MHz into the VCO */
#define PLL_N 336U
#define PLL_P 2U /* see the PLLCFGR write */
CTL_STATIC_ASSERT(PLL_P == 2U, pll_p_encoded_as_zero);
#define PLL_Q 7U
CTL_STATIC_ASSERT((BOARD_HSE_HZ % 1000000U) == 0U, hse_whole_mhz);
CTL_STATIC_ASSERT((PLL_M >= 2U) && (PLL_M <= 63U), pll_m_range);

/* At 16 MHz one poll takes at least 4 cycles: 400,000 polls is over 100 ms, ST's HSE
 * start-up allowance; the PLL locks in well under 1 ms. */
#define HSE_POLLS 400000U
#define PLL_POLLS 100000U

static void fallback(clock_tree_t *t)
{
    t->sysclk_hz = 16000000U;
    t->pclk1_hz = 16000000U;
    t->pclk2_hz = 16000000U;
    t->tim_apb1_hz = 16000000U;
    t->from_hse = 0U;
}

hal_status_t clock_init(clock_tree_t *t)
{
    fallback(t);
    RCC->CR |= RCC_CR_HSEON;
    if (hal_poll_bits(&RCC->CR, RCC_CR_HSERDY, RCC_CR_HSERDY, HSE_POLLS) != HAL_OK) {
        RCC->CR &= ~RCC_CR_HSEON;
        hal_set_error("clock: the HSE did not become ready (RCC_CR.HSERDY) within 100 ms: "
                      "no crystal, or not the BOARD_HSE_HZ one; running on the 16 MHz HSI");
        return HAL_ERR_TIMEOUT;
    }
    RCC->APB1ENR |= RCC_APB1ENR_PWR;
    PWR_CR |= PWR_CR_VOS;
    /* PLLP is encoded as P / 2 - 1 in bits 17:16: 0 for P = 2 */
    RCC->PLLCFGR = PLL_M | (PLL_N << 6U) | RCC_PLLCFGR_SRC_HSE | (PLL_Q << 24U);
    RCC->CR |= RCC_CR_PLLON;
    if (hal_poll_bits(&RCC->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY, PLL_POLLS) != HAL_OK) {
        RCC->CR &= ~(RCC_CR_PLLON | RCC_CR_HSEON);
        hal_set_error("clock: the PLL did not lock (RCC_CR.PLLRDY); running on the 16 MHz HSI");
        return HAL_ERR_TIMEOUT;
    }
    /* Flash wait states before the core speeds up (RM0090 table 10: 5 WS at 168 MHz, 3.3 V). */
    FLASH_ACR = FLASH_ACR_LATENCY_5WS | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    RCC->CFGR = RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2; /* AHB /1 */
    RCC->CFGR = (RCC->CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL;
    if (hal_poll_bits(&RCC->CFGR, RCC_CFGR_SWS_MASK, RCC_CFGR_SWS_PLL, PLL_POLLS) != HAL_OK) {
        RCC->CFGR = 0U; /* back to the HSI, every bus undivided */
        hal_set_error("clock: the switch to the PLL was not confirmed (RCC_CFGR.SWS); "
                      "running on the 16 MHz HSI");
        return HAL_ERR_TIMEOUT;
    }
    t->sysclk_hz = 168000000U;
    t->pclk1_hz = 42000000U;
    t->pclk2_hz = 84000000U;
    t->tim_apb1_hz = 84000000U;
    t->from_hse = 1U;
    return HAL_OK;
}
