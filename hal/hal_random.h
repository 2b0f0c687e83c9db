/**
 * @file hal_random.h
 * @brief HAL interface: random bytes for the XCP seeds, once at start. Implemented by
 *        hal/linux/hal_random.c (the kernel's random source, getrandom) and
 *        hal/stm32f4/hal_random.c (the STM32F405's RNG peripheral).
 *
 * The bytes key the seeds of the XCP seed & key (xcp.h): with new bytes at every start, a
 * seed does not come back after a restart, so a recorded UNLOCK key opens nothing. Where the
 * source fails (no RNG answers: qemu's STM32F405 machines model none; getrandom refused), the
 * backend falls back to what it has that differs from start to start, and hal_random_source()
 * says so; the fallbacks are weaker (documented in each backend) and the boot banner of the
 * MCU and the Linux firmware's start line name the source.
 */
#ifndef HAL_RANDOM_H
#define HAL_RANDOM_H

#include <stdint.h>

/** n random bytes into out (any n; not from an interrupt). Never fails: see the fallback. */
void hal_random(uint8_t out[], unsigned n);

/** What the last hal_random() drew from: "getrandom", "rng", or a fallback's name. */
const char *hal_random_source(void);

#endif /* HAL_RANDOM_H */
