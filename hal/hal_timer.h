/**
 * @file hal_timer.h
 * @brief HAL interface: the periodic control loop's clock. Implemented by
 *        hal/linux/hal_timer.c (CLOCK_MONOTONIC, absolute deadlines, the tick runs in the
 *        thread that calls hal_timer_wait()) and hal/stm32f4/hal_timer.c (SysTick
 *        interrupt per period, the tick runs in that interrupt; TIM5 as the 1 MHz time base).
 */
#ifndef HAL_TIMER_H
#define HAL_TIMER_H

#include <stdint.h>

#include "hal_status.h"

/** Loop statistics (only increase, except the percentiles, which are computed on demand). */
typedef struct {
    uint32_t periods;       /**< deadlines waited for */
    uint32_t overruns;      /**< missed periods: Linux, deadlines a whole period or more in
                                 the past when waited for (skipped); MCU, ticks that outlasted
                                 their period */
    uint32_t late_p50_us;   /**< wake-up lateness after the deadline, median */
    uint32_t late_p99_us;   /**< 99th percentile */
    uint32_t late_max_us;   /**< largest */
    uint32_t spun;          /**< Linux --spin-us: periods that woke before the deadline and
                                 busy-waited to it (0 on the MCU) */
} hal_timer_stats_t;

/** A function run once per period, right after the deadline. */
typedef void (*hal_tick_fn_t)(void *ctx);

/** Monotonic time in microseconds since an arbitrary start. Any context (ISR-safe). */
uint64_t hal_time_us(void);

/**
 * Have fn(ctx) called once per period: from the timer interrupt (MCU), or from
 * hal_timer_wait() after it wakes (Linux). Call before hal_timer_start(); NULL: no tick.
 * An MCU tick that outlasts its period counts as an overrun, and the missed period is not
 * run late.
 */
void hal_timer_on_tick(hal_tick_fn_t fn, void *ctx);

/**
 * Start periodic deadlines every period_us from now.
 * @return HAL_OK, HAL_ERR_ARG (period_us 0, or beyond what the timer can count; Linux: or a
 *         spin of half the period or more, hal_linux.h), or HAL_ERR_IO (MCU: the timer did
 *         not start)
 */
hal_status_t hal_timer_start(uint32_t period_us);

/**
 * Sleep until the next deadline (absolute: no drift). Linux: each deadline a whole period or
 * more in the past counts as an overrun and is skipped; the latest one, if already past,
 * runs at once and its lateness is measured. On the MCU the interrupt does that bookkeeping
 * and this waits for the next tick to have run.
 * @return HAL_OK; HAL_ERR_IO when interrupted by a signal (Linux: the caller checks its stop
 *         flag); HAL_ERR_TIMEOUT when the timer is not running (MCU: SysTick disabled)
 */
hal_status_t hal_timer_wait(void);

/** Current statistics. */
void hal_timer_stats(hal_timer_stats_t *s);

/**
 * Ask for real-time scheduling and locked memory. Returns HAL_OK, or HAL_ERR_NOT_PERMITTED
 * with hal_last_error() saying what is missing; the loop runs either way. On the MCU there
 * is nothing to ask for: HAL_OK.
 */
hal_status_t hal_realtime_setup(int priority);

#endif /* HAL_TIMER_H */
