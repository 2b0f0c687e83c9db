/**
 * @file hal_timer.h
 * @brief HAL interface: the periodic control loop's clock. Implemented by
 *        hal/linux/hal_timer.c (CLOCK_MONOTONIC, absolute deadlines) and the STM32F4 timer.
 */
#ifndef HAL_TIMER_H
#define HAL_TIMER_H

#include <stdint.h>

#include "hal_status.h"

/** Loop statistics (only increase, except the percentiles, which are computed on demand). */
typedef struct {
    uint32_t periods;       /**< deadlines waited for */
    uint32_t overruns;      /**< deadlines already past when waited for (missed periods) */
    uint32_t late_p50_us;   /**< wake-up lateness after the deadline, median */
    uint32_t late_p99_us;   /**< 99th percentile */
    uint32_t late_max_us;   /**< largest */
} hal_timer_stats_t;

/** Monotonic time in microseconds since an arbitrary start. */
uint64_t hal_time_us(void);

/** Start periodic deadlines every period_us from now. */
hal_status_t hal_timer_start(uint32_t period_us);

/**
 * Sleep until the next deadline (absolute: no drift). A deadline already past counts as an
 * overrun and the schedule skips ahead to the next future deadline.
 * @return HAL_OK, or HAL_ERR_IO when interrupted by a signal (the caller checks its stop flag)
 */
hal_status_t hal_timer_wait(void);

/** Current statistics. */
void hal_timer_stats(hal_timer_stats_t *s);

/**
 * Ask for real-time scheduling and locked memory. Returns HAL_OK, or HAL_ERR_NOT_PERMITTED
 * with hal_last_error() saying what is missing; the loop runs either way.
 */
hal_status_t hal_realtime_setup(int priority);

#endif /* HAL_TIMER_H */
