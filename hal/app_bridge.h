/**
 * @file app_bridge.h
 * @brief The glue between the HAL and the application (firmware/app.h) that every backend's
 *        main loop uses: received frames into app_on_frame(), the application's frames out
 *        through hal_can_send(), and the HAL's counters into the telemetry.
 *        Call from the one context that owns the app_t (the control tick).
 */
#ifndef APP_BRIDGE_H
#define APP_BRIDGE_H

#include <stdbool.h>

#include "app.h"

/* Frames handed to the application per tick at most: a sample is order + 1 <= 5 frames, so
 * this leaves room for bursts, yet a flood can never keep the tick, the stale fault or a
 * signal from running. What waits is read in the next period (or lost in the receive queue,
 * which the driver counts in rx_overruns). */
#define APP_BRIDGE_FRAMES_PER_TICK 64U

/** Send every frame the application has queued; a full driver queue is counted there. */
void app_bridge_send(app_t *a);

/** Copy the HAL's counters (deadline misses, error frames, dropped frames) into a->hal. */
void app_bridge_hal_stats(app_t *a);

/**
 * Hand waiting frames to the application, at most max_frames of them, so that a flood of
 * frames cannot starve the tick that calls this. With tick_on_sample (lockstep) each frame
 * that completes a fresh sample runs app_tick() and sends at once.
 * @return 0 (the queue is empty, or max_frames were taken), or the hal_can_receive() error (< 0)
 */
int app_bridge_drain(app_t *a, bool tick_on_sample, unsigned max_frames);

#endif /* APP_BRIDGE_H */
