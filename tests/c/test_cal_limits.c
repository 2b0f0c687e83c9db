/**
 * @file test_cal_limits.c
 * @brief An actuator range narrowed by calibration is met from the period it takes effect,
 *        on every output path of the application: the law's command after the limits, the
 *        hold before the stale fault, the safe output (its hold and its ramp to u_safe), a
 *        rejected sample, and the wait for the first sample. A move larger than one slew
 *        step is a jump and is flagged (PROTO_STATUS_JUMP, CTL_FLAG_JUMP); a smaller one is
 *        not, and a widened range brings back the normal slew.
 *
 * The calibration goes the way app_xcp_apply() takes it (the working page app_t.cal, marked
 * pending, applied at the start of the next tick), and once through XCP frames (DOWNLOAD).
 */
#include "test_app_common.h"

#include <stddef.h>

#include "app_xcp.h"
#include "tuning.h"

#define STEP 1.0f /* slew_per_s * ts_s of the configuration below */

static app_config_t cfg;
static app_t app;
static uint8_t counter;
static uint32_t t_us;
static const uint8_t SECRET[16] = {0xA5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

static uint64_t fake_clock_us(void)
{
    return (uint64_t)t_us;
}

static void fake_random(uint8_t out[], unsigned n)
{
    for (unsigned i = 0U; i < n; i++) {
        out[i] = (uint8_t)(0x5AU + i);
    }
}

/* The paper's controller, slew 1 per 1 ms period, the safe output held 2 periods, the
 * stale fault after 3 ticks without a sample, the reference 0; XCP off. */
static int setup(void **state)
{
    (void)state;
    memset(&cfg, 0, sizeof cfg);
    test_params_paper(&cfg.ctl);
    cfg.ctl.slew_per_s = 1000.0f;
    cfg.ctl.safe_hold_periods = 2U;
    cfg.stale_periods = 3U;
    cfg.telemetry_divider = 4U;
    counter = 0U;
    t_us = 0U;
    return (app_init(&app, &cfg) == CTL_OK) ? 0 : -1;
}

/* The same with the XCP slave on. */
static int setup_xcp(void **state)
{
    (void)setup(state);
    cfg.xcp.enabled = true;
    cfg.xcp.id_cmd = APP_XCP_ID_CMD;
    cfg.xcp.id_res = APP_XCP_ID_RES;
    cfg.xcp.secret_set = true;
    memcpy(cfg.xcp.secret, SECRET, sizeof SECRET);
    cfg.xcp.bitrate = 1000000U;
    cfg.xcp.max_load_pct = 100U;
    cfg.xcp.clock_us = fake_clock_us;
    cfg.xcp.random = fake_random;
    return (app_init(&app, &cfg) == CTL_OK) ? 0 : -1;
}

/* One tick: the command FW_ACTUATOR carries (the same as app.u) and its status bits. */
static float tick(uint8_t *status)
{
    proto_frame_t out[APP_MAX_TX];
    (void)test_app_tick(&app, out);
    float u;
    memcpy(&u, &out[0].data[2], sizeof u);
    assert_near(u, app.u, 0.0f);
    *status = out[0].data[6];
    return u;
}

/* A sample x = (x1, 0) 1 ms after the last one (again: at the same time, which the
 * controller rejects), then the tick. */
static float sample_at(float x1, bool again, uint8_t *status)
{
    proto_frame_t f[3];
    counter++;
    t_us += again ? 0U : 1000U;
    proto_encode_plant_time(&f[0], counter, t_us, 2U, 0U);
    proto_encode_plant_x(&f[1], 0U, counter, x1);
    proto_encode_plant_x(&f[2], 1U, counter, 0.0f);
    for (unsigned i = 0U; i < 3U; i++) {
        (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
    }
    return tick(status);
}

static float sample(float x1, uint8_t *status)
{
    return sample_at(x1, false, status);
}

/* n samples at x1; the last command. x1 < 0 makes the law ask for more than +u_max, x1 > 0
 * for less than -u_max. */
static float run(unsigned n, float x1, uint8_t *status)
{
    float u = 0.0f;
    for (unsigned k = 0U; k < n; k++) {
        u = sample(x1, status);
    }
    return u;
}

/* n ticks without a sample */
static float idle(unsigned n, uint8_t *status)
{
    float u = 0.0f;
    for (unsigned k = 0U; k < n; k++) {
        t_us += 1000U;
        u = tick(status);
    }
    return u;
}

/* A calibration of the range and u_safe, on the working page, applied at the next tick
 * (what app_xcp_apply() does with an accepted DOWNLOAD). */
static void calibrate(float u_min, float u_max, float u_safe)
{
    app.cal.u_min = u_min;
    app.cal.u_max = u_max;
    app.cal.u_safe = u_safe;
    assert_int_equal(ctl_tuning_check(&app.ctl, &app.cal, NULL), CTL_OK);
    app.cal_pending = true;
}

/* u within [lo, hi]; flagged a jump exactly when it moved more than a slew step from prev. */
static void check(float u, uint8_t st, float lo, float hi, float prev)
{
    if (!((u >= lo) && (u <= hi))) {
        fail_msg("u = %.9g outside [%.9g, %.9g]", (double)u, (double)lo, (double)hi);
    }
    const float move = fabsf(u - prev);
    if ((st & PROTO_STATUS_JUMP) != 0U) {
        if (!(move > STEP * (1.0f - 1e-5f))) {
            fail_msg("jump flagged for a move of %.9g (from %.9g to %.9g)", (double)move,
                     (double)prev, (double)u);
        }
    } else if (!(move <= STEP * (1.0f + 1e-5f))) {
        fail_msg("a move of %.9g (from %.9g to %.9g) not flagged as a jump", (double)move,
                 (double)prev, (double)u);
    }
}

/* (a) The law at +u_max, then u_max lowered to 1e-5 (the outside review saw |u| = 0.45 there
 * for many periods): the next period is at 1e-5, a jump, flagged; then it stays there. */
static void a_running_command_meets_a_lowered_u_max_the_next_period(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(20U, -0.2f, &st);
    assert_near(u, 10.0f, 0.0f);
    calibrate(-10.0f, 1e-5f, 0.0f);
    float prev = u;
    u = sample(-0.2f, &st);
    assert_int_equal(app.cal_applied, 1U);
    check(u, st, -10.0f, 1e-5f, prev);
    assert_true(fabsf(u) <= 1e-5f);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    assert_true((st & PROTO_STATUS_MAG_LIMIT) != 0U);
    assert_true((app.out.flags & CTL_FLAG_JUMP) != 0U);
    for (unsigned k = 0U; k < 20U; k++) {
        prev = u;
        u = sample(-0.2f, &st);
        check(u, st, -10.0f, 1e-5f, prev);
        assert_true((st & PROTO_STATUS_JUMP) == 0U);
    }
    /* both ends narrowed under a negative command */
    u = run(30U, 0.2f, &st);
    assert_true(u < -5.0f);
    calibrate(-1e-5f, 1e-5f, 0.0f);
    prev = u;
    u = sample(0.2f, &st);
    check(u, st, -1e-5f, 1e-5f, prev);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
}

/* (b) The stale fault: the safe output holds the last command, then ramps to u_safe. A
 * lowered u_max is met the next period in the hold and in the ramp. */
static void the_safe_output_meets_a_lowered_u_max_in_its_hold(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(20U, -0.2f, &st);
    u = idle(3U, &st); /* the stale fault: the safe output's hold */
    assert_true((st & PROTO_STATUS_STALE) != 0U);
    assert_near(u, 10.0f, 0.0f);
    calibrate(-10.0f, 1e-5f, 0.0f);
    float prev = u;
    u = idle(1U, &st);
    check(u, st, -10.0f, 1e-5f, prev);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    assert_true((st & PROTO_STATUS_STALE) != 0U);
    for (unsigned k = 0U; k < 10U; k++) { /* the hold, then to u_safe = 0 */
        prev = u;
        u = idle(1U, &st);
        check(u, st, -10.0f, 1e-5f, prev);
        assert_true((st & PROTO_STATUS_JUMP) == 0U);
    }
    assert_near(u, 0.0f, 0.0f);
}

static void the_safe_output_meets_a_lowered_u_max_in_its_ramp(void **state)
{
    (void)state;
    uint8_t st = 0U;
    (void)run(20U, -0.2f, &st);
    float u = idle(2U + 2U + 3U, &st); /* held 2, stale: held 2, then 9, 8, 7 */
    assert_near(u, 7.0f, 1e-6f);
    calibrate(-10.0f, 2.0f, 0.0f);
    float prev = u;
    u = idle(1U, &st);
    check(u, st, -10.0f, 2.0f, prev);
    assert_near(u, 2.0f, 0.0f);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    for (unsigned k = 0U; k < 4U; k++) { /* 1, 0, 0, 0 */
        prev = u;
        u = idle(1U, &st);
        check(u, st, -10.0f, 2.0f, prev);
    }
    assert_near(u, 0.0f, 0.0f);
}

/* The hold of the last command before the stale fault (fewer than stale_periods ticks
 * without a sample) and the safe output after a rejected sample. */
static void the_hold_before_the_stale_fault_meets_a_lowered_u_max(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(20U, -0.2f, &st);
    u = idle(1U, &st); /* one tick without a sample: held */
    assert_true((st & PROTO_STATUS_STALE) == 0U);
    assert_near(u, 10.0f, 0.0f);
    calibrate(-10.0f, 1e-5f, 0.0f);
    float prev = u;
    u = idle(1U, &st); /* still no stale fault */
    assert_int_equal(app.state, APP_RUNNING);
    check(u, st, -10.0f, 1e-5f, prev);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    for (unsigned k = 0U; k < 10U; k++) { /* the stale fault's hold and ramp follow */
        prev = u;
        u = idle(1U, &st);
        check(u, st, -10.0f, 1e-5f, prev);
    }
    assert_near(u, 0.0f, 0.0f);
}

static void a_rejected_sample_meets_a_lowered_u_max(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(20U, -0.2f, &st);
    calibrate(-10.0f, 1e-5f, 0.0f);
    float prev = u;
    u = sample_at(-0.2f, true, &st);
    assert_int_equal(app.out.status, CTL_REJECT_TIME);
    check(u, st, -10.0f, 1e-5f, prev);
    assert_true((st & PROTO_STATUS_SAFE) != 0U);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    prev = u;
    u = sample_at(-0.2f, true, &st);
    check(u, st, -10.0f, 1e-5f, prev);
}

/* (c) A slew-limited ramp in progress (0, 1, 2, 3, 4 towards +10) when u_max drops below it:
 * by more than a step, a jump; by less, the slew limit is kept and nothing jumps. */
static void a_slew_limited_ramp_meets_a_lowered_u_max(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(4U, -0.2f, &st);
    assert_near(u, 4.0f, 1e-6f);
    assert_true((st & PROTO_STATUS_SLEW_LIMIT) != 0U);
    calibrate(-10.0f, 2.5f, 0.0f);
    float prev = u;
    u = sample(-0.2f, &st);
    check(u, st, -10.0f, 2.5f, prev);
    assert_near(u, 2.5f, 0.0f);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    for (unsigned k = 0U; k < 5U; k++) {
        prev = u;
        u = sample(-0.2f, &st);
        check(u, st, -10.0f, 2.5f, prev);
        assert_near(u, 2.5f, 0.0f);
    }
}

static void a_slew_limited_ramp_meets_a_u_max_within_a_step(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(4U, -0.2f, &st);
    calibrate(-10.0f, 3.5f, 0.0f);
    const float prev = u;
    u = sample(-0.2f, &st);
    check(u, st, -10.0f, 3.5f, prev);
    assert_near(u, 3.5f, 0.0f);
    assert_true((st & PROTO_STATUS_JUMP) == 0U);
    assert_true((st & PROTO_STATUS_MAG_LIMIT) != 0U);
}

/* (d) u_min raised above the command: [0.5, 9] under the law at -10, then the stale fault
 * (u_safe 0.5), then u_safe moved to 3 while stale (a ramp, no jump). */
static void a_raised_u_min_is_met_the_next_period(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(20U, 0.2f, &st);
    assert_near(u, -10.0f, 0.0f);
    calibrate(0.5f, 9.0f, 0.5f);
    float prev = u;
    u = sample(0.2f, &st);
    check(u, st, 0.5f, 9.0f, prev);
    assert_near(u, 0.5f, 0.0f);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    for (unsigned k = 0U; k < 30U; k++) { /* samples, then a stale fault */
        prev = u;
        u = (k < 5U) ? sample(0.2f, &st) : idle(1U, &st);
        check(u, st, 0.5f, 9.0f, prev);
    }
    assert_true((st & PROTO_STATUS_STALE) != 0U);
    calibrate(0.5f, 9.0f, 3.0f);
    for (unsigned k = 0U; k < 5U; k++) {
        prev = u;
        u = idle(1U, &st);
        check(u, st, 0.5f, 9.0f, prev);
    }
    assert_near(u, 3.0f, 0.0f);
}

/* Before the first sample the command is u_safe: a range raised above it is met too. */
static void the_wait_for_the_first_sample_meets_a_raised_u_min(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = tick(&st);
    assert_int_equal(app.state, APP_WAITING);
    assert_near(u, 0.0f, 0.0f);
    calibrate(2.0f, 9.0f, 2.5f);
    float prev = u;
    u = tick(&st);
    check(u, st, 2.0f, 9.0f, prev);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    assert_true((st & PROTO_STATUS_SAFE) != 0U);
    for (unsigned k = 0U; k < 5U; k++) { /* and on to the new u_safe */
        prev = u;
        u = tick(&st);
        check(u, st, 2.0f, 9.0f, prev);
    }
    assert_near(u, 2.5f, 0.0f);
}

/* (e) The range widened again: no jump, the normal slew from where the command is. */
static void a_widened_range_slews_without_a_jump(void **state)
{
    (void)state;
    uint8_t st = 0U;
    float u = run(20U, -0.2f, &st);
    calibrate(-10.0f, 1e-5f, 0.0f);
    u = sample(-0.2f, &st);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
    calibrate(-10.0f, 10.0f, 0.0f);
    for (unsigned k = 1U; k <= 12U; k++) {
        const float prev = u;
        u = sample(-0.2f, &st);
        check(u, st, -10.0f, 10.0f, prev);
        assert_true((st & PROTO_STATUS_JUMP) == 0U);
        if (k < 10U) {
            assert_near(u, 1e-5f + (float)k * STEP, 1e-5f);
            assert_true((st & PROTO_STATUS_SLEW_LIMIT) != 0U);
        }
    }
    assert_near(u, 10.0f, 0.0f);
}

/* Random calibrations of the range and u_safe, between fresh, rejected and missing
 * samples: every period within the range in effect, and a jump flagged exactly when the
 * command moved more than a slew step. */
static void every_path_stays_in_a_randomly_calibrated_range(void **state)
{
    (void)state;
    uint32_t rng = 2024U;
    float lo = cfg.ctl.u_min;
    float hi = cfg.ctl.u_max;
    uint8_t st = 0U;
    float u = 0.0f;
    unsigned jumps = 0U;
    unsigned stale = 0U;
    for (unsigned k = 0U; k < 20000U; k++) {
        const float r = test_rand_uniform(&rng, 0.0f, 1.0f);
        if (r < 0.03f) {
            lo = test_rand_uniform(&rng, -10.0f, 8.0f);
            hi = test_rand_uniform(&rng, (lo > 0.0f) ? lo : 0.0f, 10.0f) + 0.01f;
            calibrate(lo, hi, test_rand_uniform(&rng, lo, hi));
        }
        const float x1 = test_rand_uniform(&rng, -0.3f, 0.3f);
        const float kind = test_rand_uniform(&rng, 0.0f, 1.0f);
        const unsigned periods = (kind < 0.7f) ? 1U : 8U; /* a gap: the hold, the stale fault */
        for (unsigned g = 0U; g < periods; g++) {
            const float prev = u;
            if (kind < 0.6f) {
                u = sample(x1, &st);
            } else if (kind < 0.63f) {
                u = sample_at(x1, true, &st); /* rejected: the safe output */
            } else {
                u = idle(1U, &st);
            }
            check(u, st, lo, hi, prev);
            jumps += ((st & PROTO_STATUS_JUMP) != 0U) ? 1U : 0U;
        }
        stale += (periods > 1U) ? 1U : 0U;
    }
    assert_true(jumps > 50U); /* the jumps took part */
    assert_true(stale > 50U);
}

/* Through XCP frames: DOWNLOAD of u_max into the working page, at its XCP address. */
static void xcp(proto_frame_t *r, unsigned n, const uint8_t *d)
{
    proto_frame_t out[APP_MAX_TX];
    memset(r, 0, sizeof *r);
    assert_false(app_on_frame(&app, APP_XCP_ID_CMD, (uint8_t)n, d));
    const unsigned k = app_take_tx(&app, out, APP_MAX_TX);
    assert_int_equal(k, 1U);
    assert_int_equal(out[0].id, APP_XCP_ID_RES);
    *r = out[0];
}

#define XCP(r, ...) xcp((r), sizeof((const uint8_t[]){__VA_ARGS__}), (const uint8_t[]){__VA_ARGS__})

static void a_u_max_downloaded_over_xcp_is_met_the_next_period(void **state)
{
    (void)state;
    proto_frame_t r;
    uint8_t key[XCP_KEY_LEN];
    uint8_t st = 0U;
    float u = run(20U, -0.2f, &st);
    assert_near(u, 10.0f, 0.0f);
    XCP(&r, 0xFF, 0x00); /* CONNECT, GET_SEED, UNLOCK */
    assert_int_equal(r.data[0], 0xFF);
    XCP(&r, 0xF8, 0x00, XCP_RES_CALPAG);
    xcp_key(SECRET, &r.data[2], XCP_RES_CALPAG, key);
    XCP(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]);
    assert_int_equal(r.data[0], 0xFF);
    const uint32_t addr = app.xcp.cfg.base + (uint32_t)offsetof(app_t, cal.u_max);
    const float v = 1e-5f;
    uint8_t b[4];
    memcpy(b, &v, sizeof b);
    XCP(&r, 0xF6, 0, 0, 0, (uint8_t)addr, (uint8_t)(addr >> 8), (uint8_t)(addr >> 16),
        (uint8_t)(addr >> 24)); /* SET_MTA */
    assert_int_equal(r.data[0], 0xFF);
    XCP(&r, 0xF0, 4, b[0], b[1], b[2], b[3]); /* DOWNLOAD */
    assert_int_equal(r.data[0], 0xFF);
    const float prev = u;
    u = sample(-0.2f, &st);
    assert_int_equal(app.cal_applied, 1U);
    check(u, st, -10.0f, 1e-5f, prev);
    assert_true((st & PROTO_STATUS_JUMP) != 0U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(a_running_command_meets_a_lowered_u_max_the_next_period, setup),
        cmocka_unit_test_setup(the_safe_output_meets_a_lowered_u_max_in_its_hold, setup),
        cmocka_unit_test_setup(the_safe_output_meets_a_lowered_u_max_in_its_ramp, setup),
        cmocka_unit_test_setup(the_hold_before_the_stale_fault_meets_a_lowered_u_max, setup),
        cmocka_unit_test_setup(a_rejected_sample_meets_a_lowered_u_max, setup),
        cmocka_unit_test_setup(a_slew_limited_ramp_meets_a_lowered_u_max, setup),
        cmocka_unit_test_setup(a_slew_limited_ramp_meets_a_u_max_within_a_step, setup),
        cmocka_unit_test_setup(a_raised_u_min_is_met_the_next_period, setup),
        cmocka_unit_test_setup(the_wait_for_the_first_sample_meets_a_raised_u_min, setup),
        cmocka_unit_test_setup(a_widened_range_slews_without_a_jump, setup),
        cmocka_unit_test_setup(every_path_stays_in_a_randomly_calibrated_range, setup),
        cmocka_unit_test_setup(a_u_max_downloaded_over_xcp_is_met_the_next_period, setup_xcp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
