/** @file test_ctl_actuator.c @brief The controller with the actuator as it is: a one-sided
 *  range [0, u_max] and a negative input sign (ctl.c, actuator.c; the range's and the sign's
 *  validation codes are in test_ctl_validate.c); a range a retune narrows under the command
 *  (tuning.c: XCP calibration), met by every output path from the next period. */
#include "test_common.h"

#include "tuning.h"

static ctl_params_t base;

static int setup(void **state)
{
    (void)state;
    test_params_paper(&base);
    return 0;
}

/* A plant whose g is negative, controlled with input_sign = -1, is the mirror image of the
 * one with g > 0: the same states, the same S, u_c and estimates, the command negated, under
 * both switching modes and the two anti-windup policies that look at the limits, with the
 * magnitude and slew limits acting. */
static void a_negative_input_sign_mirrors_the_command(void **state)
{
    (void)state;
    static ctl_t pos;
    static ctl_t neg;
    const ctl_switching_mode_t modes[2] = {CTL_SWITCHING_DISCRETE, CTL_SWITCHING_PAPER};
    const ctl_antiwindup_t policies[2] = {CTL_ANTIWINDUP_FREEZE, CTL_ANTIWINDUP_UC};
    for (unsigned m = 0U; m < 4U; m++) {
        ctl_params_t p = base;
        p.switching_mode = modes[m / 2U];
        p.antiwindup = policies[m % 2U];
        p.u_min = -6.5f;
        p.u_max = 6.5f;
        p.slew_per_s = 2000.0f;
        assert_int_equal(ctl_init(&pos, &p), CTL_OK);
        p.input_sign = -1.0f;
        assert_int_equal(ctl_init(&neg, &p), CTL_OK);
        double x1 = 0.2;
        double x2 = 0.0;
        unsigned limited = 0U;
        for (unsigned k = 1U; k <= 2000U; k++) {
            ctl_output_t a;
            ctl_output_t b;
            const float x[2] = {(float)x1, (float)x2};
            const float yd[3] = {0.0f, 0.0f, 0.0f};
            assert_int_equal(ctl_step(&pos, (uint64_t)k * 1000U, x, yd, &a), CTL_OK);
            assert_int_equal(ctl_step(&neg, (uint64_t)k * 1000U, x, yd, &b), CTL_OK);
            assert_near(b.u, -a.u, 0.0f);
            assert_near(b.u_law, -a.u_law, 0.0f);
            assert_near(b.u_c, a.u_c, 0.0f);
            assert_near(b.u_sw, a.u_sw, 0.0f);
            assert_int_equal(b.flags, a.flags);
            limited += ((a.flags & (CTL_FLAG_MAG_LIMIT | CTL_FLAG_SLEW_LIMIT)) != 0U) ? 1U : 0U;
            /* plant A: g = +10 with u = a.u; plant B: g = -10 with u = b.u, the same motion */
            const double push = (k > 500U && k < 900U) ? 60.0 : 0.0;
            for (unsigned sub = 0U; sub < 4U; sub++) {
                const double acc = -5.0 * x1 - 0.5 * x2 + 10.0 * (double)a.u + push;
                x1 += 0.00025 * x2;
                x2 += 0.00025 * acc;
            }
        }
        for (unsigned i = 0U; i < ctl_theta_f_size(&pos); i++) {
            assert_near(neg.theta_f[i], pos.theta_f[i], 0.0f);
        }
        assert_near(neg.theta_g[0], pos.theta_g[0], 0.0f);
        assert_true(limited > 10U); /* the limits took part */
    }
}

/* [0, u_max]: the law asks for negative forces on the paper's run, the command stops at 0
 * with the magnitude flag, and the safe output's u_safe = 0 is the actuator at rest. */
static void a_one_sided_range_stops_the_command_at_zero(void **state)
{
    (void)state;
    static ctl_t c;
    ctl_params_t p = base;
    p.u_min = 0.0f;
    assert_int_equal(ctl_init(&c, &p), CTL_OK);
    double x1 = 0.2;
    double x2 = 0.0;
    unsigned at_zero = 0U;
    for (unsigned k = 1U; k <= 2000U; k++) {
        ctl_output_t o;
        const float x[2] = {(float)x1, (float)x2};
        const float yd[3] = {0.0f, 0.0f, 0.0f};
        assert_int_equal(ctl_step(&c, (uint64_t)k * 1000U, x, yd, &o), CTL_OK);
        assert_true((o.u >= 0.0f) && (o.u <= p.u_max));
        if (o.u_law < 0.0f) {
            assert_near(o.u, 0.0f, 0.0f);
            assert_true((o.flags & CTL_FLAG_MAG_LIMIT) != 0U);
            at_zero++;
        }
        for (unsigned sub = 0U; sub < 4U; sub++) {
            const double acc = -5.0 * x1 - 0.5 * x2 + 10.0 * (double)o.u;
            x1 += 0.00025 * x2;
            x2 += 0.00025 * acc;
        }
    }
    assert_true(at_zero > 10U); /* from x1 = 0.2 the law pulls back: u < 0 asked for */
    uint32_t flags = 0U;
    for (unsigned k = 0U; k < 100U; k++) {
        assert_true(ctl_safe_step(&c, &flags) >= 0.0f);
    }
    assert_near(ctl_safe_step(&c, &flags), 0.0f, 0.0f);
}

/* ---- a range retuned under the command ------------------------------------------------ */

static const float YD0[3] = {0.0f, 0.0f, 0.0f};

/* Steps of the law at x = (x1, 0), y_d = 0, 1 ms apart from *t: x1 < 0 asks for more than
 * +u_max, x1 > 0 for less than -u_max. The last output in *o. */
static void law_steps(ctl_t *c, uint64_t *t, float x1, unsigned n, ctl_output_t *o)
{
    const float x[2] = {x1, 0.0f};
    for (unsigned k = 0U; k < n; k++) {
        *t += 1000U;
        assert_int_equal(ctl_step(c, *t, x, YD0, o), CTL_OK);
    }
}

static void retune_range(ctl_t *c, float u_min, float u_max, float u_safe)
{
    ctl_tuning_t t;
    ctl_tuning_get(&c->p, &t);
    t.u_min = u_min;
    t.u_max = u_max;
    t.u_safe = u_safe;
    assert_int_equal(ctl_retune(c, &t), CTL_OK);
}

/* the paper's law, slew 1 per period, the safe output held 2 periods */
static void init_slow(ctl_t *c)
{
    ctl_params_t p = base;
    p.slew_per_s = 1000.0f;
    p.safe_hold_periods = 2U;
    assert_int_equal(ctl_init(c, &p), CTL_OK);
}

/* The law at +u_max = 10, then u_max retuned to 1e-5 (the outside review's case): the next
 * ctl_step is at 1e-5, flagged CTL_FLAG_JUMP with the magnitude flag; the one after is not a
 * jump; widened again, the command slews back at 1 a period without a jump. */
static void the_law_meets_a_retuned_range_at_the_next_step(void **state)
{
    (void)state;
    static ctl_t c;
    ctl_output_t o;
    uint64_t t = 0U;
    init_slow(&c);
    law_steps(&c, &t, -0.2f, 20U, &o);
    assert_near(o.u, 10.0f, 0.0f);
    retune_range(&c, -10.0f, 1e-5f, 0.0f);
    law_steps(&c, &t, -0.2f, 1U, &o);
    assert_near(o.u, 1e-5f, 0.0f);
    assert_true((o.flags & CTL_FLAG_JUMP) != 0U);
    assert_true((o.flags & CTL_FLAG_MAG_LIMIT) != 0U);
    assert_true((o.flags & CTL_FLAG_FROZEN) != 0U); /* a limit acted: the adaptation held */
    law_steps(&c, &t, -0.2f, 1U, &o);
    assert_near(o.u, 1e-5f, 0.0f);
    assert_true((o.flags & CTL_FLAG_JUMP) == 0U);
    retune_range(&c, -10.0f, 10.0f, 0.0f);
    for (unsigned k = 1U; k <= 9U; k++) {
        law_steps(&c, &t, -0.2f, 1U, &o);
        assert_near(o.u, 1e-5f + (float)k, 1e-5f);
        assert_true((o.flags & CTL_FLAG_SLEW_LIMIT) != 0U);
        assert_true((o.flags & CTL_FLAG_JUMP) == 0U);
    }
    /* u_min raised above the command at -10 */
    law_steps(&c, &t, 0.2f, 40U, &o);
    assert_near(o.u, -10.0f, 0.0f);
    retune_range(&c, 0.5f, 9.0f, 0.5f);
    law_steps(&c, &t, 0.2f, 1U, &o);
    assert_near(o.u, 0.5f, 0.0f);
    assert_true((o.flags & CTL_FLAG_JUMP) != 0U);
}

/* The safe output (ctl_safe_step): in its hold and in its ramp to u_safe, a range retuned
 * under the command is met at the next period, a jump flagged; then the hold and the ramp go
 * on from there within the range. A rejected sample runs the same path. */
static void the_safe_output_meets_a_retuned_range(void **state)
{
    (void)state;
    static ctl_t c;
    ctl_output_t o;
    uint64_t t = 0U;
    uint32_t flags = 0U;
    init_slow(&c);
    law_steps(&c, &t, -0.2f, 20U, &o);
    assert_near(ctl_safe_step(&c, &flags), 10.0f, 0.0f); /* held */
    retune_range(&c, -10.0f, 1e-5f, 0.0f);
    assert_near(ctl_safe_step(&c, &flags), 1e-5f, 0.0f); /* still in the hold */
    assert_int_equal(flags, CTL_FLAG_SAFE | CTL_FLAG_MAG_LIMIT | CTL_FLAG_JUMP);
    assert_near(ctl_safe_step(&c, &flags), 0.0f, 0.0f); /* the ramp: 1e-5 -> 0 in a step */
    assert_int_equal(flags, CTL_FLAG_SAFE);
    /* in the ramp: 10, held 2, 9, 8, 7, then u_max 2 */
    retune_range(&c, -10.0f, 10.0f, 0.0f);
    law_steps(&c, &t, -0.2f, 20U, &o);
    assert_near(o.u, 10.0f, 0.0f);
    float u = 0.0f;
    for (unsigned k = 0U; k < 5U; k++) {
        u = ctl_safe_step(&c, &flags);
    }
    assert_near(u, 7.0f, 1e-6f);
    retune_range(&c, -10.0f, 2.0f, 0.0f);
    assert_near(ctl_safe_step(&c, &flags), 2.0f, 0.0f);
    assert_int_equal(flags, CTL_FLAG_SAFE | CTL_FLAG_MAG_LIMIT | CTL_FLAG_JUMP);
    assert_near(ctl_safe_step(&c, &flags), 1.0f, 0.0f);
    assert_int_equal(flags, CTL_FLAG_SAFE);
    /* a rejected sample after the retune */
    retune_range(&c, -10.0f, 10.0f, 0.0f);
    law_steps(&c, &t, -0.2f, 20U, &o);
    retune_range(&c, -10.0f, 1e-5f, 0.0f);
    const float bad[2] = {NAN, 0.0f};
    t += 1000U;
    assert_int_equal(ctl_step(&c, t, bad, YD0, &o), CTL_REJECT_NONFINITE);
    assert_near(o.u, 1e-5f, 0.0f);
    assert_near(o.u_law, 1e-5f, 0.0f);
    assert_true((o.flags & (CTL_FLAG_SAFE | CTL_FLAG_JUMP)) == (CTL_FLAG_SAFE | CTL_FLAG_JUMP));
    /* less than a step outside: met at the slew limit, no jump */
    retune_range(&c, -10.0f, 10.0f, 0.0f);
    law_steps(&c, &t, -0.2f, 20U, &o);
    retune_range(&c, -10.0f, 9.5f, 0.0f);
    assert_near(ctl_safe_step(&c, &flags), 9.5f, 0.0f);
    assert_int_equal(flags, CTL_FLAG_SAFE | CTL_FLAG_MAG_LIMIT);
}

/* ctl_hold: the last command held, within a retuned range (the application's hold before
 * its stale fault). */
static void the_hold_meets_a_retuned_range(void **state)
{
    (void)state;
    static ctl_t c;
    ctl_output_t o;
    uint64_t t = 0U;
    uint32_t flags = 0xFFU;
    init_slow(&c);
    law_steps(&c, &t, -0.2f, 20U, &o);
    assert_near(ctl_hold(&c, &flags), 10.0f, 0.0f);
    assert_int_equal(flags, 0U);
    retune_range(&c, -10.0f, 9.5f, 0.0f);
    assert_near(ctl_hold(&c, &flags), 9.5f, 0.0f);
    assert_int_equal(flags, CTL_FLAG_MAG_LIMIT);
    retune_range(&c, -10.0f, 1e-5f, 0.0f);
    assert_near(ctl_hold(&c, NULL), 1e-5f, 0.0f);
    retune_range(&c, 2.0f, 9.0f, 2.0f);
    assert_near(ctl_hold(&c, &flags), 2.0f, 0.0f);
    assert_int_equal(flags, CTL_FLAG_MAG_LIMIT | CTL_FLAG_JUMP);
    assert_near(ctl_hold(&c, &flags), 2.0f, 0.0f);
    assert_int_equal(flags, 0U);
    assert_int_equal(c.safe_periods, 0U); /* not the safe output */
}

/* Random retunes of the range between law steps, rejected samples, safe output periods and
 * holds, under both anti-windup policies that look at the limits and both input signs:
 * every command within the range in effect, a move of more than a slew step only flagged
 * CTL_FLAG_JUMP, and the flag only on such a move. */
static void every_path_stays_in_a_randomly_retuned_range(void **state)
{
    (void)state;
    static ctl_t c;
    for (unsigned m = 0U; m < 4U; m++) {
        ctl_params_t p = base;
        p.slew_per_s = 1000.0f;
        p.safe_hold_periods = 3U;
        p.antiwindup = (m % 2U == 0U) ? CTL_ANTIWINDUP_FREEZE : CTL_ANTIWINDUP_UC;
        p.input_sign = (m < 2U) ? 1.0f : -1.0f;
        assert_int_equal(ctl_init(&c, &p), CTL_OK);
        uint32_t rng = 99U + m;
        float lo = p.u_min;
        float hi = p.u_max;
        float u = p.u_safe;
        uint64_t t = 0U;
        unsigned jumps = 0U;
        for (unsigned k = 0U; k < 20000U; k++) {
            if (test_rand_uniform(&rng, 0.0f, 1.0f) < 0.03f) {
                lo = test_rand_uniform(&rng, -10.0f, 8.0f);
                hi = test_rand_uniform(&rng, (lo > 0.0f) ? lo : 0.0f, 10.0f) + 0.01f;
                retune_range(&c, lo, hi, test_rand_uniform(&rng, lo, hi));
            }
            const float kind = test_rand_uniform(&rng, 0.0f, 1.0f);
            const float x[2] = {test_rand_uniform(&rng, -0.3f, 0.3f), 0.0f};
            const float bad[2] = {NAN, 0.0f};
            uint32_t flags = 0U;
            float v = 0.0f;
            ctl_output_t o;
            t += 1000U;
            if (kind < 0.6f) {
                assert_int_equal(ctl_step(&c, t, x, YD0, &o), CTL_OK);
                v = o.u;
                flags = o.flags;
            } else if (kind < 0.7f) {
                assert_int_equal(ctl_step(&c, t, bad, YD0, &o), CTL_REJECT_NONFINITE);
                v = o.u;
                flags = o.flags;
            } else if (kind < 0.9f) {
                v = ctl_safe_step(&c, &flags);
            } else {
                v = ctl_hold(&c, &flags);
            }
            if (!((v >= lo) && (v <= hi))) {
                fail_msg("u = %.9g outside [%.9g, %.9g] (k %u)", (double)v, (double)lo,
                         (double)hi, k);
            }
            const bool jump = ((flags & CTL_FLAG_JUMP) != 0U);
            const float move = fabsf(v - u);
            assert_true(jump ? (move > 1.0f - 1e-5f) : (move <= 1.0f + 1e-5f));
            assert_true(!jump || ((flags & CTL_FLAG_MAG_LIMIT) != 0U));
            jumps += jump ? 1U : 0U;
            u = v;
        }
        assert_true(jumps > 50U);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(a_negative_input_sign_mirrors_the_command, setup),
        cmocka_unit_test_setup(a_one_sided_range_stops_the_command_at_zero, setup),
        cmocka_unit_test_setup(the_law_meets_a_retuned_range_at_the_next_step, setup),
        cmocka_unit_test_setup(the_safe_output_meets_a_retuned_range, setup),
        cmocka_unit_test_setup(the_hold_meets_a_retuned_range, setup),
        cmocka_unit_test_setup(every_path_stays_in_a_randomly_retuned_range, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
