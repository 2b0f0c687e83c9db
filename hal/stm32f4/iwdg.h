/**
 * @file iwdg.h
 * @brief The independent watchdog (IWDG, clocked by the ~32 kHz LSI). Once started it cannot
 *        be stopped; the firmware feeds it from the main loop only when the control tick has
 *        run since the last feed, so a stuck loop or a stopped timer both end in a reset.
 *        The watchdog is frozen while a debugger halts the core.
 */
#ifndef IWDG_H
#define IWDG_H

#include <stdbool.h>
#include <stdint.h>

#include "hal_status.h"

/**
 * Start with a time-out of timeout_ms (1..4095; LSI / 32 = 1 ms per count, +-50 % with the
 * LSI's spread).
 * @return HAL_OK, HAL_ERR_ARG, or HAL_ERR_TIMEOUT when the prescaler or reload update was not
 *         confirmed within 10 ms (IWDG_SR); the watchdog then runs with its reset values
 *         (about 512 ms)
 */
hal_status_t iwdg_start(uint32_t timeout_ms);

/** Reload the counter. Main loop. */
void iwdg_feed(void);

/** True when the last reset came from the watchdog. Reads and then clears the reset flags;
 *  call once at boot. */
bool iwdg_caused_last_reset(void);

#endif /* IWDG_H */
