/** @file test_app_sources.c @brief The two-sources fault (app.h, APP_SOURCES_WINDOW): two
 *  producers of samples are named; one plant that starts, restarts and loses frames is not. */
#include "test_app_common.h"

static app_config_t cfg;
static app_t app;

static int setup(void **state)
{
    (void)state;
    test_app_config(&cfg, 1U);
    return (app_init(&app, &cfg) == CTL_OK) ? 0 : -1;
}

/* One sample of an order-2 plant; parts is a bit mask of the frames sent (1: PLANT_TIME,
 * 2: PLANT_X1, 4: PLANT_X2), so that a lost frame can be left out. */
static void feed_parts(uint8_t counter, uint32_t t_us, uint8_t flags, unsigned parts)
{
    proto_frame_t f[3];
    proto_encode_plant_time(&f[0], counter, t_us, 2U, flags);
    proto_encode_plant_x(&f[1], 0U, counter, 0.1f);
    proto_encode_plant_x(&f[2], 1U, counter, 0.0f);
    for (unsigned i = 0U; i < 3U; i++) {
        if ((parts & (1U << i)) != 0U) {
            (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
        }
    }
}

static void feed(uint8_t counter, uint32_t t_us, uint8_t flags)
{
    feed_parts(counter, t_us, flags, 7U);
}

/* A tick; returns FW_ACTUATOR and sets *fault_state from FW_TLM_HEALTH (0x205; divider
 * 1). */
static proto_frame_t tick(unsigned *fault_state)
{
    proto_frame_t out[APP_MAX_TX];
    const unsigned n = test_app_tick(&app, out);
    for (unsigned i = 0U; i < n; i++) {
        if (out[i].id == PROTO_ID_TLM_FIRST + 5U) {
            *fault_state = out[i].data[0];
        }
    }
    return out[0];
}

static void one_plant_that_starts_restarts_and_loses_frames_is_not_two(void **state)
{
    (void)state;
    unsigned fs = 99U;
    uint8_t c = 1U;
    uint32_t t = 0U;
    uint32_t expected = 0U;
    for (unsigned k = 0U; k < 1000U; k++, c++, t += 1000U) {
        if (k == 500U) { /* the plant's process restarted: time and counter from the start */
            c = 1U;
            t = 0U;
            feed(c, t, PROTO_FLAG_RESTART);
            expected++;
        } else if (k % 7U == 3U) {
            feed_parts(c, t, 0U, 5U); /* PLANT_X1 lost: an incomplete sample */
        } else if (k % 50U == 11U) {
            /* nothing this period: a whole sample lost */
        } else if (k % 97U == 5U) { /* a frame received twice (CAN's double reception) */
            feed(c, t, (k == 0U) ? PROTO_FLAG_RESTART : 0U);
            feed_parts(c, t, 0U, 2U);
            expected++;
        } else {
            feed(c, t, (k == 0U) ? PROTO_FLAG_RESTART : 0U);
            expected++;
        }
        (void)tick(&fs);
        assert_false(app.two_sources);
        assert_int_not_equal(fs, APP_FAULT_TWO_SOURCES);
    }
    assert_int_equal(app.source_faults, 0);
    assert_int_equal(app.restarts, 1); /* the start does not count, the restart does */
    assert_true(app.rx.stats.bad_counter >= 5U); /* the double receptions, spread out */
    assert_int_equal(app.controlled, expected);
}

static void a_second_producer_is_named_and_the_output_goes_safe(void **state)
{
    (void)state;
    unsigned fs = 99U;
    for (uint8_t k = 1U; k <= 20U; k++) { /* one plant, controlled */
        feed(k, (uint32_t)k * 1000U, 0U);
        (void)tick(&fs);
    }
    assert_int_equal(fs, APP_RUNNING);
    const uint32_t controlled = app.controlled;
    proto_frame_t act = {0};
    unsigned periods = 0U;
    /* a second producer, 100 counters behind and its own time: every one of its frames is a
     * stale counter */
    for (uint8_t k = 21U; (k < 60U) && !app.two_sources; k++) {
        feed((uint8_t)(k - 100U), (uint32_t)k * 1000U + 500000U, 0U);
        feed(k, (uint32_t)k * 1000U, 0U);
        act = tick(&fs);
        periods++;
    }
    assert_true(app.two_sources);
    assert_int_equal(app.source_faults, 1);
    assert_true(periods <= 4U); /* 3 stale frames a period: more than 10 within 4 */
    assert_int_equal(fs, APP_FAULT_TWO_SOURCES);
    assert_true((act.data[6] & PROTO_STATUS_SAFE) != 0U);
    /* in the fault, samples are answered (their counter echoed) but not controlled */
    const uint32_t in_fault = app.controlled;
    const uint8_t next = (uint8_t)(20U + periods + 1U);
    feed(next, (uint32_t)next * 1000U, 0U);
    act = tick(&fs);
    assert_int_equal(act.data[7], next);
    assert_true((act.data[6] & PROTO_STATUS_SAFE) != 0U);
    assert_int_equal(app.controlled, in_fault);
    assert_true(in_fault - controlled <= 4U);
}

static void a_quiet_window_ends_the_fault_and_the_plant_is_controlled_again(void **state)
{
    (void)state;
    unsigned fs = 99U;
    uint8_t c = 1U;
    uint32_t t = 1000U;
    for (unsigned k = 0U; k < 30U; k++, c++, t += 1000U) { /* two producers */
        feed((uint8_t)(c + 128U), t + 700000U, 0U);
        feed(c, t, 0U);
        (void)tick(&fs);
    }
    assert_true(app.two_sources);
    unsigned quiet = 0U;
    while (app.two_sources && (quiet < 4U * APP_SOURCES_WINDOW)) { /* the second one stops */
        feed(c, t, 0U);
        (void)tick(&fs);
        c++;
        t += 1000U;
        quiet++;
    }
    assert_false(app.two_sources);
    /* the rest of this window; the next, in which the counters resynchronise and the time
     * base moves back to the remaining plant's (one restart); one whole window without */
    assert_true(quiet <= 3U * APP_SOURCES_WINDOW);
    assert_true(quiet > APP_SOURCES_WINDOW);
    assert_int_equal(app.source_faults, 1);
    const uint32_t controlled = app.controlled;
    feed(c, t, 0U);
    const proto_frame_t act = tick(&fs);
    assert_int_equal(app.controlled, controlled + 1U);
    assert_int_equal(fs, APP_RUNNING);
    assert_int_equal(act.data[7], c);
    assert_int_equal(app.ctl.count.rejected_time, 0); /* the controller's clock increased */
}

/* Under load a plant's first sample goes unanswered for many periods: lockstep and real-time
 * plants resend it, under a new counter, with PROTO_FLAG_RESTART and time 0, until it is
 * answered. That is one start: restarts counts each (as before), the source check none. */
static void a_start_resent_for_many_periods_is_one_plant(void **state)
{
    (void)state;
    unsigned fs = 99U;
    uint8_t c = 1U;
    for (unsigned k = 0U; k < 3U * APP_SOURCES_WINDOW; k++, c++) {
        feed(c, 0U, PROTO_FLAG_RESTART);
        (void)tick(&fs);
    }
    assert_true(app.restarts >= 3U * APP_SOURCES_WINDOW - 1U);
    assert_int_equal(app.source_restarts, 0);
    for (unsigned k = 1U; k < 200U; k++, c++) {
        feed(c, k * 1000U, 0U);
        (void)tick(&fs);
    }
    assert_false(app.two_sources);
    assert_int_equal(app.source_faults, 0);
    assert_int_equal(fs, APP_RUNNING);
    /* a restart at another time (a second plant's start in a run) still counts */
    feed(c, 0U, PROTO_FLAG_RESTART);
    (void)tick(&fs);
    assert_int_equal(app.source_restarts, 1);
}

static void the_threshold_is_more_than_max_events_in_a_window(void **state)
{
    (void)state;
    unsigned fs = 99U;
    uint8_t c = 1U;
    /* align to a window: the check of tick k uses the window that began at k - k % W */
    for (unsigned k = 0U; k < APP_SOURCES_WINDOW; k++, c++) {
        feed(c, (uint32_t)c * 1000U, 0U);
        (void)tick(&fs);
    }
    const uint32_t base = app.rx.stats.bad_counter;
    for (unsigned k = 0U; k < APP_SOURCES_WINDOW - 1U; k++, c++) {
        feed(c, (uint32_t)c * 1000U, 0U);
        if (app.rx.stats.bad_counter - base < APP_SOURCES_MAX_EVENTS) {
            feed_parts(c, (uint32_t)c * 1000U, 0U, 2U); /* one repeated frame */
        }
        (void)tick(&fs);
    }
    assert_int_equal(app.rx.stats.bad_counter - base, APP_SOURCES_MAX_EVENTS);
    assert_false(app.two_sources); /* exactly the maximum: one plant's bad luck */
    feed(c, (uint32_t)c * 1000U, 0U); /* the next window's first tick: its check of the */
    (void)tick(&fs);                  /* window that ends counts 10, not more */
    c++;
    assert_false(app.two_sources);
    feed(c, (uint32_t)c * 1000U, 0U);
    for (unsigned j = 0U; j <= APP_SOURCES_MAX_EVENTS; j++) { /* 11 in the new window */
        feed_parts(c, (uint32_t)c * 1000U, 0U, 2U);
    }
    (void)tick(&fs);
    assert_true(app.two_sources);
    assert_int_equal(app.source_faults, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(one_plant_that_starts_restarts_and_loses_frames_is_not_two, setup),
        cmocka_unit_test_setup(a_second_producer_is_named_and_the_output_goes_safe, setup),
        cmocka_unit_test_setup(a_quiet_window_ends_the_fault_and_the_plant_is_controlled_again,
                               setup),
        cmocka_unit_test_setup(the_threshold_is_more_than_max_events_in_a_window, setup),
        cmocka_unit_test_setup(a_start_resent_for_many_periods_is_one_plant, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
