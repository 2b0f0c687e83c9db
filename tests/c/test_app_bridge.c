/** @file test_app_bridge.c @brief The HAL glue against a stand-in CAN driver: a flood of
 *  frames cannot keep the tick from running. */
#include "test_common.h"

#include "app_bridge.h"
#include "hal_can.h"
#include "hal_timer.h"
#include "params_json.h"

/* ---- stand-in driver: an endless source of frames --------------------------------------- */
static unsigned frames_given;
static unsigned frames_sent;
static int source_error;

int hal_can_receive(hal_can_frame_t *f)
{
    if (source_error != 0) {
        return source_error;
    }
    f->id = 0x150U; /* inside the plant's block, not a plant frame: unknown id */
    f->len = 8U;
    memset(f->data, 0, sizeof f->data);
    frames_given++;
    return 1;
}

hal_status_t hal_can_send(const hal_can_frame_t *f)
{
    (void)f;
    frames_sent++;
    return HAL_OK;
}

void hal_can_stats(hal_can_stats_t *s)
{
    memset(s, 0, sizeof *s);
}

void hal_timer_stats(hal_timer_stats_t *s)
{
    memset(s, 0, sizeof *s);
}

static app_t app;

static int setup(void **state)
{
    (void)state;
    static app_config_t cfg;
    char err[256];
    assert_true(params_load_file("host_sim/scenarios/paper_params.json", &cfg, err, sizeof err));
    assert_int_equal(app_init(&app, &cfg), CTL_OK);
    frames_given = 0U;
    frames_sent = 0U;
    source_error = 0;
    return 0;
}

static void a_flood_is_read_in_bounded_portions(void **state)
{
    (void)state;
    assert_int_equal(app_bridge_drain(&app, false, APP_BRIDGE_FRAMES_PER_TICK), 0);
    assert_int_equal(frames_given, APP_BRIDGE_FRAMES_PER_TICK);
    assert_int_equal(app.rx.stats.unknown_id, APP_BRIDGE_FRAMES_PER_TICK);
    /* one good sample puts the application to work ... */
    proto_frame_t f[3];
    proto_encode_plant_time(&f[0], 1U, 1000U, 2U, 0U);
    proto_encode_plant_x(&f[1], 0U, 1U, -0.5f);
    proto_encode_plant_x(&f[2], 1U, 1U, 0.0f);
    for (unsigned i = 0U; i < 3U; i++) {
        (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
    }
    app_tick(&app);
    assert_int_equal(app.state, APP_RUNNING);
    /* ... then the flood: each tick still runs, goes stale without samples, and sends */
    for (unsigned k = 0U; k < 20U; k++) {
        assert_int_equal(app_bridge_drain(&app, false, APP_BRIDGE_FRAMES_PER_TICK), 0);
        app_tick(&app);
        app_bridge_send(&app);
    }
    assert_int_equal(frames_given, 21U * APP_BRIDGE_FRAMES_PER_TICK);
    assert_true(app.stale_faults >= 1U);
    assert_true(frames_sent >= 20U); /* an actuator frame every tick */
}

static void a_read_error_is_returned(void **state)
{
    (void)state;
    source_error = (int)HAL_ERR_IO;
    assert_int_equal(app_bridge_drain(&app, true, 8U), (int)HAL_ERR_IO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(a_flood_is_read_in_bounded_portions, setup),
        cmocka_unit_test_setup(a_read_error_is_returned, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
