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

/** Send every frame the application has queued; a full driver queue is counted there. */
void app_bridge_send(app_t *a);

/** Copy the HAL's counters (deadline misses, error frames, dropped frames) into a->hal. */
void app_bridge_hal_stats(app_t *a);

/**
 * Hand every waiting frame to the application. With tick_on_sample (lockstep) each frame
 * that completes a fresh sample runs app_tick() and sends at once.
 * @return 0 when the receive queue is empty, or the hal_can_receive() error (< 0)
 */
int app_bridge_drain(app_t *a, bool tick_on_sample);

#endif /* APP_BRIDGE_H */
