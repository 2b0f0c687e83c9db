/** @file hal_status.c @brief Last-error text and bounded register waits of the STM32F4 HAL. */
#include "hal_stm32f4.h"
#include "hal_timer.h"

static const char *last_error = "no error";

const char *hal_last_error(void)
{
    return last_error;
}

void hal_set_error(const char *text)
{
    last_error = (text != NULL) ? text : "unknown error";
}

hal_status_t hal_poll_bits(const reg32_t *reg, uint32_t mask, uint32_t want, uint32_t max_polls)
{
    for (uint32_t i = 0U; i < max_polls; i++) {
        if ((*reg & mask) == want) {
            return HAL_OK;
        }
    }
    return ((*reg & mask) == want) ? HAL_OK : HAL_ERR_TIMEOUT;
}

hal_status_t hal_wait_bits_us(const reg32_t *reg, uint32_t mask, uint32_t want,
                              uint32_t timeout_us)
{
    const uint64_t start = hal_time_us();
    const uint64_t max_polls = (uint64_t)timeout_us * 64U;
    for (uint64_t i = 0U; i < max_polls; i++) {
        if ((*reg & mask) == want) {
            return HAL_OK;
        }
        if ((hal_time_us() - start) >= timeout_us) {
            break;
        }
    }
    return ((*reg & mask) == want) ? HAL_OK : HAL_ERR_TIMEOUT;
}
