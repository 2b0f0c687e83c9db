/** @file app_bridge.c @brief HAL <-> application glue (see app_bridge.h). */
#include "app_bridge.h"

#include <string.h>

#include "hal_can.h"
#include "hal_timer.h"

void app_bridge_send(app_t *a)
{
    proto_frame_t out[APP_MAX_TX];
    const unsigned n = app_take_tx(a, out, APP_MAX_TX);
    for (unsigned i = 0U; i < n; i++) {
        hal_can_frame_t f;
        f.id = out[i].id;
        f.len = out[i].len;
        memcpy(f.data, out[i].data, 8U);
        (void)hal_can_send(&f); /* a failure is counted by the driver */
    }
}

void app_bridge_hal_stats(app_t *a)
{
    hal_can_stats_t cs;
    hal_timer_stats_t ts;
    hal_can_stats(&cs);
    hal_timer_stats(&ts);
    a->hal.deadline_misses = ts.overruns;
    a->hal.error_frames = cs.error_frames;
    a->hal.tx_dropped = cs.tx_dropped;
}

int app_bridge_drain(app_t *a, bool tick_on_sample, unsigned max_frames)
{
    hal_can_frame_t f;
    int r = 0;
    for (unsigned n = 0U; n < max_frames; n++) {
        r = hal_can_receive(&f);
        if (r != 1) {
            break;
        }
        if (app_on_frame(a, f.id, f.len, f.data) && tick_on_sample) {
            app_bridge_hal_stats(a);
            app_tick(a);
            app_bridge_send(a);
        } else if (a->n_tx > 0U) {
            app_bridge_send(a); /* an XCP response: at once, not with the next tick */
        } else {
            /* a frame of a sample, or nothing to answer */
        }
    }
    return (r < 0) ? r : 0;
}
