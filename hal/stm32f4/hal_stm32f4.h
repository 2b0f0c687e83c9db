/**
 * @file hal_stm32f4.h
 * @brief Internals shared by the STM32F4 backend's files: the last-error text and bounded
 *        waits on register bits. Not part of the HAL interface.
 */
#ifndef HAL_STM32F4_H
#define HAL_STM32F4_H

#include <stdint.h>

#include "clock.h"
#include "hal_status.h"
#include "stm32f4.h"

/** Set hal_last_error()'s text (a string literal: no formatting on the MCU). */
void hal_set_error(const char *text);

/**
 * Poll until (*reg & mask) == want, at most max_polls reads (used before the timers run).
 * @return HAL_OK or HAL_ERR_TIMEOUT
 */
hal_status_t hal_poll_bits(const reg32_t *reg, uint32_t mask, uint32_t want, uint32_t max_polls);

/**
 * Poll until (*reg & mask) == want for at most timeout_us of hal_time_us(). A backstop of
 * 64 polls per microsecond ends the wait too if the time base itself has stopped.
 * @return HAL_OK or HAL_ERR_TIMEOUT
 */
hal_status_t hal_wait_bits_us(const reg32_t *reg, uint32_t mask, uint32_t want,
                              uint32_t timeout_us);

/** Put pin 0..15 of a port into alternate function af 0..15, very high speed. */
void gpio_alternate(gpio_regs_t *g, uint32_t pin, uint32_t af);

/**
 * Tell the backend what the clock tree runs at (after clock_init()) and start the 1 MHz
 * time base (TIM5) that hal_time_us() and hal_wait_bits_us() read. Call once, before any
 * other HAL call; the pointer is kept.
 */
void hal_stm32f4_init(const clock_tree_t *t);

/** The clock tree given to hal_stm32f4_init(). */
const clock_tree_t *hal_stm32f4_clock(void);

/** Mask interrupts; returns the previous PRIMASK for irq_restore(). */
static inline uint32_t irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}

/** Restore the PRIMASK irq_save() returned. */
static inline void irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}

#endif /* HAL_STM32F4_H */
