/** @file test_ctl_actuator.c @brief The controller with the actuator as it is: a one-sided
 *  range [0, u_max] and a negative input sign (ctl.c, actuator.c; the range's and the sign's
 *  validation codes are in test_ctl_validate.c). */
#include "test_common.h"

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(a_negative_input_sign_mirrors_the_command, setup),
        cmocka_unit_test_setup(a_one_sided_range_stops_the_command_at_zero, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
