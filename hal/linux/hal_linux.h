/** @file hal_linux.h @brief Internals shared by the Linux HAL files. */
#ifndef HAL_LINUX_H
#define HAL_LINUX_H

#include <stdint.h>

#include "hal_status.h"

/** Set the text hal_last_error() returns. */
void hal_set_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/**
 * Linux only: wake spin_us before each deadline and busy-wait (on clock_gettime) the rest,
 * so that the tick no longer waits for the kernel's timer wake-up. It costs spin_us per
 * period of a core. 0 (the default) sleeps to the deadline. Call before hal_timer_start(),
 * which refuses (HAL_ERR_ARG) a spin of half a period or more.
 */
void hal_linux_timer_spin(uint32_t spin_us);

/**
 * Linux only: run the calling thread on CPU cpu alone. Returns HAL_OK, or HAL_ERR_ARG when
 * this process may not use that CPU (hal_last_error() names the CPUs allowed) or the kernel
 * refuses the affinity (hal_last_error() says why).
 */
hal_status_t hal_linux_pin_cpu(unsigned cpu);

/** Linux only: the next deadline hal_timer_wait() sleeps to, on hal_time_us()'s clock (0
 *  before hal_timer_start()), so the loop can do other work until shortly before it. */
uint64_t hal_linux_timer_deadline_us(void);

#endif /* HAL_LINUX_H */
