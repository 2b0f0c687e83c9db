/** @file fuzz_can.c @brief Arbitrary frames into the application (protocol checks, sample
 *  assembly, the controller, the stale fault): each 11 input bytes are one frame (id low,
 *  id high, length, 8 data bytes), and every 4th frame is followed by a tick. */
#include <string.h>

#include "app.h"
#define FUZZ_WITH_PAPER_CONFIG
#include "props.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static app_t app;
    FUZZ_CHECK(app_init(&app, paper_config()) == CTL_OK);
    unsigned frames = 0U;
    for (size_t at = 0U; (at + 11U) <= size; at += 11U) {
        const uint32_t id = (uint32_t)data[at] | ((uint32_t)(data[at + 1U] & 0x07U) << 8U);
        /* make plant ids likely: half the frames land in 0x100..0x104 */
        const uint32_t fid = ((data[at + 1U] & 0x80U) != 0U) ? (0x100U + (id % 5U)) : id;
        const uint8_t len = (uint8_t)(data[at + 2U] % 10U);
        (void)app_on_frame(&app, fid, len, &data[at + 3U]);
        frames++;
        if ((frames % 4U) == 0U) {
            app_tick(&app);
            proto_frame_t out[APP_MAX_TX];
            (void)app_take_tx(&app, out, APP_MAX_TX);
            FUZZ_CHECK(isfinite(app.u) && (app.u >= app.ctl.p.u_min) &&
                       (app.u <= app.ctl.p.u_max));
        }
    }
    const proto_rx_stats_t *s = &app.rx.stats;
    FUZZ_CHECK(s->samples <= frames);
    return 0;
}
