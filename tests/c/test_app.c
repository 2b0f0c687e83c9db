/** @file test_app.c @brief The application tick: control, stale fault, restarts, telemetry. */
#include "test_app_common.h"

static app_config_t cfg;
static app_t app;

static int setup(void **state)
{
    (void)state;
    test_app_config(&cfg, 4U);
    return (app_init(&app, &cfg) == CTL_OK) ? 0 : -1;
}

static void feed(uint8_t counter, uint32_t t_us, float x1, float x2, uint8_t flags)
{
    proto_frame_t f[3];
    proto_encode_plant_time(&f[0], counter, t_us, 2U, flags);
    proto_encode_plant_x(&f[1], 0U, counter, x1);
    proto_encode_plant_x(&f[2], 1U, counter, x2);
    for (unsigned i = 0U; i < 3U; i++) {
        (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
    }
}

static proto_frame_t actuator_of_tick(void)
{
    proto_frame_t out[APP_MAX_TX];
    (void)test_app_tick(&app, out);
    return out[0];
}

static void waits_safely_for_the_first_sample(void **state)
{
    (void)state;
    const proto_frame_t f = actuator_of_tick();
    assert_true((f.data[6] & PROTO_STATUS_SAFE) != 0U);
    assert_int_equal(app.state, APP_WAITING);
    assert_int_equal(app.controlled, 0);
}

static void a_sample_is_controlled_with_the_reference(void **state)
{
    (void)state;
    feed(1U, 0U, 0.05f, 0.0f, 0U);
    const proto_frame_t f = actuator_of_tick();
    assert_int_equal(app.controlled, 1);
    assert_int_equal(f.data[7], 1); /* echo */
    /* y_d(0) = 0, y_d'(0) = 0.5: S = (x2 - 0.5) + 10 (x1 - 0) */
    assert_near(app.out.s, (0.0 - 0.5) + 10.0 * 0.05, 1e-6);
    float u;
    memcpy(&u, &f.data[2], sizeof u);
    assert_near(u, app.out.u, 0.0f);
}

static void stale_after_the_configured_periods_then_recovers(void **state)
{
    (void)state;
    feed(1U, 0U, 0.0f, 0.5f, 0U);
    (void)actuator_of_tick();
    proto_frame_t f = actuator_of_tick(); /* missing 1 */
    assert_true((f.data[6] & PROTO_STATUS_STALE) == 0U);
    (void)actuator_of_tick(); /* missing 2 */
    f = actuator_of_tick();   /* missing 3: stale */
    assert_true((f.data[6] & PROTO_STATUS_STALE) != 0U);
    float u;
    memcpy(&u, &f.data[2], sizeof u);
    assert_near(u, cfg.ctl.u_safe, 0.0f);
    assert_int_equal(app.state, APP_STALE);
    assert_int_equal(app.stale_faults, 1);
    (void)actuator_of_tick();
    assert_int_equal(app.stale_faults, 1); /* counted once */
    feed(99U, 5000U, 0.0f, 0.5f, 0U); /* any counter after a stale fault */
    f = actuator_of_tick();
    assert_true((f.data[6] & PROTO_STATUS_STALE) == 0U);
    assert_int_equal(app.state, APP_RUNNING);
    assert_int_equal(app.recoveries, 1);
}

/* The stale fault moves the command to u_safe at the slew limit too (it used to jump). */
static void the_stale_fault_moves_to_u_safe_at_the_slew_limit(void **state)
{
    (void)state;
    app_config_t c = cfg;
    c.ctl.slew_per_s = 500.0f; /* 0.5 per tick */
    c.ctl.u_safe = -2.0f;
    c.ctl.switching = false;
    c.stale_periods = 2U;
    assert_int_equal(app_init(&app, &c), CTL_OK);
    for (uint8_t k = 1U; k <= 30U; k++) {
        feed(k, (uint32_t)k * 1000U, 0.0f, -0.05f, 0U);
        (void)actuator_of_tick();
    }
    float prev;
    memcpy(&prev, &actuator_of_tick().data[2], sizeof prev); /* missing 1: held */
    assert_true(prev > 0.0f);
    unsigned stale_ticks = 0U;
    for (unsigned k = 0U; k < 40U; k++) {
        proto_frame_t f = actuator_of_tick();
        float u;
        memcpy(&u, &f.data[2], sizeof u);
        assert_true(prev - u <= 0.5f + 1e-6f);
        assert_true(u >= -2.0f);
        stale_ticks += ((f.data[6] & PROTO_STATUS_STALE) != 0U) ? 1U : 0U;
        assert_true((f.data[6] & PROTO_STATUS_JUMP) == 0U);
        prev = u;
    }
    assert_true(stale_ticks >= 39U);
    assert_near(prev, -2.0f, 0.0f);
}

static void plant_restart_keeps_the_controller_clock_increasing(void **state)
{
    (void)state;
    for (uint8_t k = 1U; k <= 5U; k++) {
        feed(k, (uint32_t)k * 1000U, 0.0f, 0.5f, 0U);
        (void)actuator_of_tick();
    }
    feed(1U, 0U, 0.0f, 0.5f, PROTO_FLAG_RESTART);
    (void)actuator_of_tick();
    assert_int_equal(app.restarts, 1);
    assert_int_equal(app.controlled, 6);
    assert_int_equal(app.ctl.count.rejected_time, 0); /* the controller saw increasing time */
    /* 32-bit wrap of the plant time is not a restart */
    feed(2U, 0xFFFFFC18U, 0.0f, 0.5f, 0U);
    (void)actuator_of_tick();
    feed(3U, 1000U, 0.0f, 0.5f, 0U);
    (void)actuator_of_tick();
    assert_int_equal(app.restarts, 1);
    assert_int_equal(app.ctl.count.rejected_time, 0);
}

static void telemetry_every_divider_ticks(void **state)
{
    (void)state;
    proto_frame_t out[APP_MAX_TX];
    unsigned groups = 0U;
    for (unsigned k = 1U; k <= 8U; k++) {
        app_tick(&app);
        const unsigned n = app_take_tx(&app, out, APP_MAX_TX);
        if (n > 1U) {
            groups++;
            assert_int_equal(n, 8U); /* actuator + 7 telemetry frames */
            assert_int_equal(out[1].id, PROTO_ID_TLM_FIRST);
            assert_int_equal(out[7].id, PROTO_ID_TLM_LAST);
            assert_int_equal(out[7].data[0], (uint8_t)(app.tlm_count - 1U)); /* group counter */
        }
    }
    assert_int_equal(groups, 2);
}

/* Real time: FW_SYNC right behind FW_ACTUATOR, ahead of the telemetry, with its counter and
 * the firmware's time; a sample answering SYNC k is controlled at the next tick. */
static void sync_follows_the_command_each_tick(void **state)
{
    (void)state;
    proto_frame_t out[APP_MAX_TX];
    for (unsigned k = 0U; k < 8U; k++) {
        if (k > 0U) {
            feed((uint8_t)k, (k - 1U) * 1000U, 0.01f, 0.0f, (k == 1U) ? PROTO_FLAG_RESTART : 0U);
        }
        app_tick_sync(&app, 5000U + 1000U * k);
        const unsigned n = app_take_tx(&app, out, APP_MAX_TX);
        assert_true(n == 2U || n == 9U); /* + the telemetry group every 4th tick */
        assert_int_equal(out[0].id, PROTO_ID_ACTUATOR);
        assert_int_equal(out[1].id, PROTO_ID_SYNC);
        assert_int_equal(out[1].len, 8U);
        assert_int_equal(out[1].data[0], (uint8_t)k);                           /* counter */
        assert_int_equal(out[1].data[1], proto_frame_crc(PROTO_ID_SYNC, out[1].data)); /* CRC */
        uint32_t t;
        memcpy(&t, &out[1].data[4], sizeof t);
        assert_int_equal(t, 5000U + 1000U * k);
        if (k > 0U) {
            assert_int_equal(out[0].data[7], (uint8_t)k); /* echoes the sample of SYNC k-1 */
        }
        if (n == 9U) {
            assert_int_equal(out[2].id, PROTO_ID_TLM_FIRST);
            assert_int_equal(out[8].id, PROTO_ID_TLM_LAST); /* FW_TLM_TIME: this tick's time */
            uint32_t tt;
            memcpy(&tt, &out[8].data[4], sizeof tt);
            assert_int_equal(tt, 5000U + 1000U * k);
        }
    }
    assert_int_equal(app.controlled, 7);
    assert_int_equal(app.hal.tx_dropped, 0);
}

static void bad_configuration_is_rejected(void **state)
{
    (void)state;
    app_config_t bad = cfg;
    bad.stale_periods = 0U;
    assert_int_equal(app_init(&app, &bad), CTL_ERR_APP_CONFIG);
    bad = cfg;
    bad.ctl.s_lim = 0.0f;
    assert_int_equal(app_init(&app, &bad), CTL_ERR_S_LIM);
    /* a reference whose y_d'' overflows (order 2): named, not "non-finite" */
    bad = cfg;
    bad.ref.n_sines = 1U;
    bad.ref.amplitude[0] = 1e30f;
    bad.ref.omega_rad_s[0] = 1e5f;
    assert_int_equal(app_init(&app, &bad), CTL_ERR_REFERENCE);
    /* an impossible order is the controller's error, not the reference's */
    bad.ctl.order = 9U;
    assert_int_equal(app_init(&app, &bad), CTL_ERR_ORDER);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(waits_safely_for_the_first_sample, setup),
        cmocka_unit_test_setup(a_sample_is_controlled_with_the_reference, setup),
        cmocka_unit_test_setup(stale_after_the_configured_periods_then_recovers, setup),
        cmocka_unit_test_setup(the_stale_fault_moves_to_u_safe_at_the_slew_limit, setup),
        cmocka_unit_test_setup(plant_restart_keeps_the_controller_clock_increasing, setup),
        cmocka_unit_test_setup(telemetry_every_divider_ticks, setup),
        cmocka_unit_test_setup(sync_follows_the_command_each_tick, setup),
        cmocka_unit_test_setup(bad_configuration_is_rejected, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
