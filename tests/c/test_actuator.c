/** @file test_actuator.c @brief Magnitude and slew limits at, just below and above, both signs;
 *  a one-sided range [0, u_max] and an offset one; a range narrowed under the last command
 *  (a calibration): met at once, a jump flagged when it is more than a slew step away. */
#include "test_common.h"

#include "actuator.h"

static const actuator_limits_t lim = {-5.0f, 5.0f, 1000.0f}; /* slew: 1 unit per 1 ms period */
static const float ts = 0.001f;

static void magnitude_limit(void **state)
{
    (void)state;
    const float below = nextafterf(5.0f, 0.0f);
    const float above = nextafterf(5.0f, 10.0f);
    const float cases[][3] = {
        /* u_cmd, expected u, expected flag; u_prev = u_cmd's side so the slew never acts */
        {below, below, 0.0f}, {5.0f, 5.0f, 0.0f},   {above, 5.0f, 1.0f},
        {-below, -below, 0.0f}, {-5.0f, -5.0f, 0.0f}, {-above, -5.0f, 1.0f},
        {1e30f, 5.0f, 1.0f},  {-1e30f, -5.0f, 1.0f},
    };
    for (unsigned i = 0U; i < sizeof cases / sizeof cases[0]; i++) {
        const float u_prev = (cases[i][0] > 0.0f) ? 5.0f : -5.0f;
        const actuator_output_t o = actuator_limit(&lim, cases[i][0], u_prev, ts);
        assert_near(o.u, cases[i][1], 0.0f);
        assert_int_equal(o.mag_limited, cases[i][2] > 0.5f);
        assert_false(o.slew_limited);
    }
}

static void slew_limit(void **state)
{
    (void)state;
    const float step = 1000.0f * 0.001f;
    const float u_prev = 1.0f;
    /* exactly one step up/down: allowed */
    actuator_output_t o = actuator_limit(&lim, u_prev + step, u_prev, ts);
    assert_near(o.u, u_prev + step, 0.0f);
    assert_false(o.slew_limited);
    o = actuator_limit(&lim, u_prev - step, u_prev, ts);
    assert_near(o.u, u_prev - step, 0.0f);
    assert_false(o.slew_limited);
    /* just below the step */
    o = actuator_limit(&lim, u_prev + 0.999f * step, u_prev, ts);
    assert_false(o.slew_limited);
    o = actuator_limit(&lim, u_prev - 0.999f * step, u_prev, ts);
    assert_false(o.slew_limited);
    /* just above */
    o = actuator_limit(&lim, u_prev + 1.001f * step, u_prev, ts);
    assert_near(o.u, u_prev + step, 1e-6f);
    assert_true(o.slew_limited);
    o = actuator_limit(&lim, u_prev - 1.001f * step, u_prev, ts);
    assert_near(o.u, u_prev - step, 1e-6f);
    assert_true(o.slew_limited);
    assert_false(o.mag_limited);
}

static void both_limits_together(void **state)
{
    (void)state;
    /* from 0 towards +100: magnitude caps at 5, then the slew allows 1 */
    actuator_output_t o = actuator_limit(&lim, 100.0f, 0.0f, ts);
    assert_near(o.u, 1.0f, 0.0f);
    assert_true(o.mag_limited);
    assert_true(o.slew_limited);
    /* at the magnitude limit already: only the magnitude limit acts */
    o = actuator_limit(&lim, -100.0f, -5.0f, ts);
    assert_near(o.u, -5.0f, 0.0f);
    assert_true(o.mag_limited);
    assert_false(o.slew_limited);
    /* the result never exceeds either limit over a random sequence */
    uint32_t rng = 7U;
    float u = 0.0f;
    for (unsigned k = 0U; k < 100000U; k++) {
        const float cmd = test_rand_uniform(&rng, -50.0f, 50.0f);
        const actuator_output_t r = actuator_limit(&lim, cmd, u, ts);
        assert_true(fabsf(r.u) <= 5.0f);
        assert_true(fabsf(r.u - u) <= 1.0f * (1.0f + 1e-6f));
        u = r.u;
    }
}
static void one_sided_and_offset_ranges(void **state)
{
    (void)state;
    /* a heater or a coil: [0, 8]; a negative command stops at 0, with the flag */
    const actuator_limits_t heater = {0.0f, 8.0f, 1000.0f};
    actuator_output_t o = actuator_limit(&heater, -3.0f, 0.0f, ts);
    assert_near(o.u, 0.0f, 0.0f);
    assert_true(o.mag_limited);
    assert_false(o.slew_limited);
    o = actuator_limit(&heater, nextafterf(0.0f, 1.0f), 0.0f, ts);
    assert_false(o.mag_limited);
    o = actuator_limit(&heater, 9.0f, 8.0f, ts);
    assert_near(o.u, 8.0f, 0.0f);
    assert_true(o.mag_limited);
    /* an offset range [2, 6]: both edges hold, and a command between passes untouched */
    const actuator_limits_t offset = {2.0f, 6.0f, 1000.0f};
    o = actuator_limit(&offset, 1.0f, 2.5f, ts);
    assert_near(o.u, 2.0f, 0.0f);
    assert_true(o.mag_limited);
    o = actuator_limit(&offset, 3.0f, 2.5f, ts);
    assert_near(o.u, 3.0f, 0.0f);
    assert_false(o.mag_limited || o.slew_limited);
    /* from the range's bottom the slew still limits the way up */
    o = actuator_limit(&heater, 100.0f, 0.0f, ts);
    assert_near(o.u, 1.0f, 0.0f);
    assert_true(o.mag_limited && o.slew_limited);
    /* never outside the range over a random sequence */
    uint32_t rng = 11U;
    float u = 0.0f;
    for (unsigned k = 0U; k < 100000U; k++) {
        const actuator_output_t r =
            actuator_limit(&heater, test_rand_uniform(&rng, -50.0f, 50.0f), u, ts);
        assert_true((r.u >= 0.0f) && (r.u <= 8.0f));
        u = r.u;
    }
}

/* The range narrowed under the last command (XCP calibration of u_min or u_max): the result
 * is in the new range whatever u_prev was. Further than a slew step from u_prev, it is the
 * range's end nearest u_prev (the smallest move that meets it), a jump, flagged with the
 * magnitude and slew flags; within a step, the slew limit holds and nothing jumps. */
static void a_narrowed_range_is_met_at_once_and_a_jump_is_flagged(void **state)
{
    (void)state;
    const actuator_limits_t low = {-10.0f, 1e-5f, 1000.0f}; /* u_max lowered to 1e-5 */
    const float cmds[] = {10.0f, 1e-5f, 0.0f, -1e-6f, -50.0f};
    for (unsigned i = 0U; i < sizeof cmds / sizeof cmds[0]; i++) {
        const actuator_output_t o = actuator_limit(&low, cmds[i], 10.0f, ts);
        assert_near(o.u, 1e-5f, 0.0f); /* 10 -> 1e-5, whatever the law asks */
        assert_true(o.jumped);
        assert_true(o.mag_limited && o.slew_limited);
    }
    const actuator_limits_t raised = {0.5f, 9.0f, 1000.0f}; /* u_min raised to 0.5 */
    actuator_output_t o = actuator_limit(&raised, -10.0f, -10.0f, ts);
    assert_near(o.u, 0.5f, 0.0f);
    assert_true(o.jumped && o.mag_limited);
    o = actuator_limit(&raised, 5.0f, -10.0f, ts);
    assert_near(o.u, 0.5f, 0.0f);
    assert_true(o.jumped);
    /* within one step of the range: the slew limit is met, no jump */
    o = actuator_limit(&raised, 5.0f, -0.4f, ts);
    assert_near(o.u, 0.6f, 1e-6f);
    assert_true(o.slew_limited);
    assert_false(o.jumped || o.mag_limited);
    o = actuator_limit(&raised, -5.0f, -0.4f, ts);
    assert_near(o.u, 0.5f, 0.0f);
    assert_true(o.mag_limited);
    assert_false(o.jumped || o.slew_limited);
    /* exactly one step above u_max: reached at the slew limit; a float more: a jump */
    const actuator_limits_t two = {-5.0f, 2.0f, 1000.0f};
    o = actuator_limit(&two, 0.0f, 3.0f, ts);
    assert_near(o.u, 2.0f, 0.0f);
    assert_false(o.jumped);
    o = actuator_limit(&two, 0.0f, nextafterf(3.0f, 4.0f), ts);
    assert_near(o.u, 2.0f, 0.0f);
    assert_true(o.jumped);
    /* within the range the limits never jump (the other tests), nor from u_prev at its ends */
    o = actuator_limit(&lim, -100.0f, 5.0f, ts);
    assert_near(o.u, 4.0f, 0.0f);
    assert_false(o.jumped);
}

/* Random ranges, last commands anywhere and commands: always inside the range; a move of
 * more than one step only when u_prev's distance to the range is more than one step, then to
 * the range's nearest end, and flagged exactly then. */
static void any_last_command_meets_any_range(void **state)
{
    (void)state;
    uint32_t rng = 23U;
    for (unsigned k = 0U; k < 200000U; k++) {
        const float lo = test_rand_uniform(&rng, -10.0f, 8.0f);
        const float hi = lo + test_rand_uniform(&rng, 1e-6f, 10.0f);
        const float slew = test_rand_uniform(&rng, 10.0f, 5000.0f);
        const actuator_limits_t l = {lo, hi, slew};
        const float step = slew * ts;
        const float u_prev = test_rand_uniform(&rng, -30.0f, 30.0f);
        const float cmd = test_rand_uniform(&rng, -50.0f, 50.0f);
        const actuator_output_t o = actuator_limit(&l, cmd, u_prev, ts);
        assert_true((o.u >= lo) && (o.u <= hi));
        const float dist = (u_prev > hi) ? (u_prev - hi) : ((u_prev < lo) ? (lo - u_prev) : 0.0f);
        const float tol = 1e-5f; /* u_prev +- step rounds to float */
        if (o.jumped) {
            assert_true(dist > step - tol);
            assert_near(o.u, (u_prev > hi) ? hi : lo, 0.0f);
        } else {
            assert_true(dist <= step + tol);
            assert_true(fabsf(o.u - u_prev) <= step + tol);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(magnitude_limit),
        cmocka_unit_test(slew_limit),
        cmocka_unit_test(both_limits_together),
        cmocka_unit_test(one_sided_and_offset_ranges),
        cmocka_unit_test(a_narrowed_range_is_met_at_once_and_a_jump_is_flagged),
        cmocka_unit_test(any_last_command_meets_any_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
