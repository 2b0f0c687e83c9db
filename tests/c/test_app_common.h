/**
 * @file test_app_common.h
 * @brief Shared fixture for the cmocka tests of the application layer (app.h): the paper's
 *        configuration with a one-sine reference, and a tick that checks its first frame.
 */
#ifndef TEST_APP_COMMON_H
#define TEST_APP_COMMON_H

#include "test_common.h"

#include "app.h"

/** The paper's controller (test_params_paper), a 0.5 sin(t) reference, a stale fault after
 *  3 periods without a sample and telemetry every `telemetry_divider` periods. */
static inline void test_app_config(app_config_t *cfg, uint16_t telemetry_divider)
{
    memset(cfg, 0, sizeof *cfg);
    test_params_paper(&cfg->ctl);
    cfg->ref.n_sines = 1U;
    cfg->ref.amplitude[0] = 0.5f;
    cfg->ref.omega_rad_s[0] = 1.0f;
    cfg->stale_periods = 3U;
    cfg->telemetry_divider = telemetry_divider;
}

/** One tick of app; its frames go to out (room for APP_MAX_TX). The first is FW_ACTUATOR,
 *  every tick (asserted). Returns how many frames there are. */
static inline unsigned test_app_tick(app_t *app, proto_frame_t out[APP_MAX_TX])
{
    app_tick(app);
    const unsigned n = app_take_tx(app, out, APP_MAX_TX);
    assert_true(n >= 1U);
    assert_int_equal(out[0].id, PROTO_ID_ACTUATOR);
    return n;
}

#endif /* TEST_APP_COMMON_H */
