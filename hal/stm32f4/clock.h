/**
 * @file clock.h
 * @brief STM32F4 clock tree: 168 MHz SYSCLK from the HSE through the main PLL.
 *
 * HSE (BOARD_HSE_HZ) / M -> 1 MHz, x N=336 -> VCO 336 MHz, / P=2 -> SYSCLK 168 MHz,
 * / Q=7 -> 48 MHz (USB, SDIO). AHB 168 MHz, APB1 42 MHz (timers 84 MHz), APB2 84 MHz
 * (timers 168 MHz). Flash: 5 wait states, prefetch and caches on; regulator scale 1.
 *
 * Every wait on the hardware is bounded by a poll count (the timers are not running yet).
 * When the HSE or the PLL does not come up, the core stays on the 16 MHz HSI with every bus
 * at 16 MHz, and clock_init() says so: the control loop still runs (its timer is programmed
 * from the frequencies reported here), the console reports it, and the caller decides.
 * Call once from main() before any peripheral is set up. Not for interrupt context.
 */
#ifndef CLOCK_H
#define CLOCK_H

#include <stdint.h>

#include "hal_status.h"

/** What the clock tree runs at after clock_init(). */
typedef struct {
    uint32_t sysclk_hz;     /**< core and AHB */
    uint32_t pclk1_hz;      /**< APB1 (bxCAN, TIM2..5 interface) */
    uint32_t pclk2_hz;      /**< APB2 (USART1) */
    uint32_t tim_apb1_hz;   /**< clock of the APB1 timers (2 x pclk1 when APB1 is divided) */
    uint8_t from_hse;       /**< 1: PLL from the HSE; 0: HSI fallback */
} clock_tree_t;

/**
 * Switch to 168 MHz from the HSE.
 * @return HAL_OK, or HAL_ERR_TIMEOUT when the HSE, the PLL or the clock switch did not
 *         answer in time (then *t describes the HSI fallback and hal_last_error() names the
 *         step that failed).
 */
hal_status_t clock_init(clock_tree_t *t);

#endif /* CLOCK_H */
