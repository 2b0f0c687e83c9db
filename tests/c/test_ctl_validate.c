/** @file test_ctl_validate.c @brief Controller validation (ctl_validate.c): the accepted
 *  configuration, every rejection code with the field it names, ctl_init() leaving the
 *  controller untouched on error, and every accepted set (crafted ones, the PARAMS.json
 *  corpus, the library's designs) stepping at rest and within |S| <= S_LIM without
 *  CTL_REJECT_NUMERIC. */
#define _POSIX_C_SOURCE 200809L /* opendir: the corpus folders (a host test, not firmware) */

#include "test_common.h"

#include <dirent.h>
#include <float.h>
#include <stdio.h>

#include "params_json.h"

static ctl_params_t base;
static ctl_t ctl;

static int setup(void **state)
{
    (void)state;
    test_params_paper(&base);
    return 0;
}

static void valid_configuration_is_accepted(void **state)
{
    (void)state;
    assert_int_equal(ctl_validate(&base), CTL_OK);
    assert_int_equal(ctl_init(&ctl, &base), CTL_OK);
    assert_int_equal(ctl_theta_f_size(&ctl), 9);
    assert_int_equal(ctl_theta_g_size(&ctl), 1);
    assert_near(ctl.theta_g[0], 1.0f, 0.0f);
    assert_near(ctl.u_prev, 0.0f, 0.0f);
}

typedef void (*mutate_fn)(ctl_params_t *p);

static void m_order0(ctl_params_t *p) { p->order = 0U; }
static void m_order_big(ctl_params_t *p) { p->order = (uint8_t)(CTL_MAX_ORDER + 1); }
static void m_nan_ks(ctl_params_t *p) { p->k_s = NAN; }
static void m_inf_theta(ctl_params_t *p) { p->f.theta0[3] = INFINITY; }
static void m_nan_centre(ctl_params_t *p) { p->f.centre[7][1] = NAN; }
static void m_ts0(ctl_params_t *p) { p->ts_s = 0.0f; }
static void m_lambda_neg(ctl_params_t *p) { p->lambda = -1.0f; }
static void m_ks0(ctl_params_t *p) { p->k_s = 0.0f; }
static void m_phi0(ctl_params_t *p) { p->phi = 0.0f; }
static void m_slim_eq_phi(ctl_params_t *p) { p->s_lim = p->phi; }
static void m_slim_below_phi(ctl_params_t *p) { p->s_lim = 0.5f * p->phi; }
static void m_gm0(ctl_params_t *p) { p->g_m = 0.0f; }
static void m_d_neg(ctl_params_t *p) { p->d_g = -1e-6f; }
static void m_neurons(ctl_params_t *p) { p->g.n_neurons = (uint8_t)(CTL_MAX_NEURONS + 1); }
static void m_width0(ctl_params_t *p) { p->f.sigma[2][0] = 0.0f; }
static void m_width_tiny(ctl_params_t *p) { p->f.sigma[2][0] = 1e-45f; }
static void m_box_order(ctl_params_t *p) { p->f.lower[0] = 70.0f; }
static void m_theta_outside(ctl_params_t *p) { p->g.theta0[0] = 20.0f; }
static void m_delta0(ctl_params_t *p) { p->f.delta = 0.0f; }
static void m_gamma0(ctl_params_t *p) { p->g.gamma[0] = 0.0f; }
static void m_gbox_zero(ctl_params_t *p) { p->g.delta = 0.6f; }       /* 0.6 - 0.6 = 0 */
static void m_gbox_straddle(ctl_params_t *p)
{
    p->g.lower[0] = -1.0f;
    p->g.theta0[0] = 0.5f;
}
static void m_umax0(ctl_params_t *p) { p->u_max = 0.0f; }
static void m_slew_neg(ctl_params_t *p) { p->slew_per_s = -1.0f; }
static void m_antiwindup(ctl_params_t *p) { p->antiwindup = (ctl_antiwindup_t)7; }
static void m_safe(ctl_params_t *p) { p->u_safe = 11.0f; }
static void m_umin_eq(ctl_params_t *p) { p->u_min = p->u_max; }
static void m_sign_half(ctl_params_t *p) { p->input_sign = 0.5f; }
static void m_sign_nan(ctl_params_t *p) { p->input_sign = NAN; }
static void m_sign_zero(ctl_params_t *p) { p->input_sign = 0.0f; }
static void m_umin_above(ctl_params_t *p) { p->u_min = 12.0f; }
static void m_umin_nan(ctl_params_t *p) { p->u_min = NAN; }
static void m_safe_below(ctl_params_t *p) { p->u_min = 0.0f; p->u_safe = -0.5f; }
static void m_ts_sub_us(ctl_params_t *p) { p->ts_s = 4e-7f; }
static void m_ts_huge(ctl_params_t *p) { p->ts_s = 1e30f; }
static void m_omega_low(ctl_params_t *p) { p->f.lower[4] = -3.4e38f; p->f.delta = 1e38f; }
static void m_omega_high(ctl_params_t *p) { p->f.upper[4] = 3.4e38f; p->f.delta = 1e38f; }
static void m_switch_sum(ctl_params_t *p)
{
    for (unsigned i = 0U; i < 9U; i++) {
        p->f.lower[i] = -3e38f;
        p->f.upper[i] = 3e38f;
        p->f.theta0[i] = 0.0f;
    }
    p->f.delta = 1e30f;
}
static void m_switch_gain(ctl_params_t *p) { p->d_f = 1e30f; p->g_m = 1e-9f; }
static void m_switch_gain_g(ctl_params_t *p) { p->d_g = 1e37f; }
static void m_lambda_pow(ctl_params_t *p)
{
    p->order = 4U;
    p->lambda = 1e13f;
    for (unsigned i = 0U; i < 8U; i++) {
        p->f.sigma[i][2] = 1.0f;
        p->f.sigma[i][3] = 1.0f;
    }
}
/* sets ctl_validate used to accept that no step at rest or in |S| <= S_LIM could compute */
static void m_gm_above_box(ctl_params_t *p) { p->g_m = 20.0f; }  /* g box [0.6, 13.75] */
static void m_gm_huge(ctl_params_t *p) { p->g_m = 3e38f; p->g.theta0[0] = 0.6f; }
static void m_f_bias_min(ctl_params_t *p) { p->f.lower[8] = -FLT_MAX; p->f.theta0[8] = -FLT_MAX; }
static void m_f_sum_omega(ctl_params_t *p)
{
    for (unsigned i = 0U; i < 9U; i++) {
        p->f.lower[i] = -3e37f;
        p->f.upper[i] = 3e37f;
        p->f.theta0[i] = 0.0f;
    }
    p->f.upper[5] = 3.2e37f;
    p->f.delta = 1e37f; /* sum M_i of the box 2.7e38 is finite, over Omega_delta it is not */
}
static void m_ks_max(ctl_params_t *p) { p->k_s = FLT_MAX; }
static void m_ks_max_wide(ctl_params_t *p) /* in the region, K_S S / den overflows */
{
    p->k_s = FLT_MAX;
    p->s_lim = 1.0f;
    p->g.theta0[0] = 0.6f;
}
static void m_d_huge(ctl_params_t *p) { p->d = 1e38f; }
static void m_g_near_zero(ctl_params_t *p)
{
    p->g.lower[0] = 2e-40f; /* Omega_delta from 1e-40: C = (g_m - theta xi) / theta = inf */
    p->g.delta = 1e-40f;
}
static void m_g_rate_near_zero(ctl_params_t *p)
{
    p->g.lower[0] = 2e-39f; /* C up to 5e37 is finite, the rate gamma S_Delta C u_c is not */
    p->g.delta = 1e-39f;
}
static void m_g_negative_far(ctl_params_t *p)
{
    p->g.lower[0] = -3.3e38f; /* C's numerator g_m - theta xi reaches g_m + 3.3e38 */
    p->g.upper[0] = -1.0f;
    p->g.theta0[0] = -2.0f;
    p->g_m = 2e38f;
}
static void m_g_den(ctl_params_t *p) /* sum M_g 3.3e38, sum_i (b_i + delta) 3.5e38 */
{
    p->g.n_neurons = 1U;
    p->g.sigma[0][0] = 1.0f;
    p->g.sigma[0][1] = 1.0f;
    for (unsigned i = 0U; i < 2U; i++) {
        p->g.lower[i] = 2e37f;
        p->g.upper[i] = 1.65e38f;
        p->g.theta0[i] = 2e37f;
        p->g.gamma[i] = 2000.0f;
    }
    p->g.delta = 1e37f;
}
static void m_rate_f(ctl_params_t *p) { p->f.gamma[2] = 1e38f; p->s_lim = 100.0f; }
static void m_rate_g(ctl_params_t *p) { p->g.gamma[0] = 1e36f; }
static void m_switch_at_uc(ctl_params_t *p) { p->d_g = 1e33f; p->g_m = 1e-3f; }
/* accepted sets near the bounds: they must step in the region */
static void m_ks_big_no_adapt(ctl_params_t *p) { p->k_s = 1e37f; p->adapt = false; }
static void m_f_bias_big(ctl_params_t *p) { p->f.lower[8] = -1e30f; p->f.theta0[8] = -1e30f; }
static void m_g_near_zero_ok(ctl_params_t *p) { p->g.lower[0] = 2e-30f; p->g.delta = 1e-30f; }
static void m_rate_g_no_adapt(ctl_params_t *p) { p->g.gamma[0] = 1e35f; p->adapt = false; }
static void m_slew_resolution(ctl_params_t *p) { p->slew_per_s = 1e-9f; } /* step 1e-12 at 10 */
static void m_slew_below_half_ulp(ctl_params_t *p) { p->slew_per_s = 4e-4f; } /* 4e-7 at 10 */
static void m_slew_resolution_umin(ctl_params_t *p)
{
    p->u_min = -1e4f; /* the larger magnitude is u_min's: spacing 9.8e-4 there */
    p->slew_per_s = 0.4f; /* 4e-4 per period, below half of it */
}
static void m_slew_step(ctl_params_t *p) { p->slew_per_s = 1e-40f; }
static void m_slew_step_huge(ctl_params_t *p) { p->slew_per_s = 3e38f; p->ts_s = 100.0f; }

static void each_rejected_configuration(void **state)
{
    (void)state;
    const struct {
        const char *what;
        mutate_fn mutate;
        ctl_status_t expect;
        const char *where;
    } cases[] = {
        {"order 0", m_order0, CTL_ERR_ORDER, "order"},
        {"order over max", m_order_big, CTL_ERR_ORDER, "order"},
        {"NaN K_S", m_nan_ks, CTL_ERR_NONFINITE, "k_s"},
        {"Inf theta0", m_inf_theta, CTL_ERR_NONFINITE, "f.theta0[3]"},
        {"NaN centre", m_nan_centre, CTL_ERR_NONFINITE, "f.centres[7][1]"},
        {"Ts 0", m_ts0, CTL_ERR_PERIOD, "ts_s"},
        {"lambda < 0", m_lambda_neg, CTL_ERR_GAIN, "lambda"},
        {"K_S 0", m_ks0, CTL_ERR_GAIN, "k_s"},
        {"Phi 0", m_phi0, CTL_ERR_PHI, "phi"},
        {"S_LIM = Phi", m_slim_eq_phi, CTL_ERR_S_LIM, "s_lim"},
        {"S_LIM < Phi", m_slim_below_phi, CTL_ERR_S_LIM, "s_lim"},
        {"g_m 0", m_gm0, CTL_ERR_G_MIN, "g_m"},
        {"D_g < 0", m_d_neg, CTL_ERR_BOUND, "d_g"},
        {"too many neurons", m_neurons, CTL_ERR_NEURONS, "g.centres"},
        {"sigma 0", m_width0, CTL_ERR_WIDTH, "f.sigma[2][0]"},
        {"sigma denormal", m_width_tiny, CTL_ERR_WIDTH, "f.sigma[2][0]"},
        {"lower > upper", m_box_order, CTL_ERR_BOX, "f.lower[0]"},
        {"theta0 outside box", m_theta_outside, CTL_ERR_BOX, "g.theta0[0]"},
        {"delta 0", m_delta0, CTL_ERR_DELTA, "f.delta"},
        {"gamma 0", m_gamma0, CTL_ERR_GAMMA, "g.gamma[0]"},
        {"g Omega_delta touches 0", m_gbox_zero, CTL_ERR_G_BOX_ZERO, "g.lower[0]"},
        {"g box straddles 0", m_gbox_straddle, CTL_ERR_G_BOX_ZERO, NULL},
        {"u_max 0", m_umax0, CTL_ERR_ACTUATOR, "actuator.u_max"},
        {"u_min = u_max", m_umin_eq, CTL_ERR_ACTUATOR_RANGE, "actuator.u_min"},
        {"input_sign 0.5", m_sign_half, CTL_ERR_INPUT_SIGN, "actuator.input_sign"},
        {"input_sign NaN", m_sign_nan, CTL_ERR_INPUT_SIGN, "actuator.input_sign"},
        {"input_sign 0", m_sign_zero, CTL_ERR_INPUT_SIGN, "actuator.input_sign"},
        {"u_min > u_max", m_umin_above, CTL_ERR_ACTUATOR_RANGE, "actuator.u_min"},
        {"NaN u_min", m_umin_nan, CTL_ERR_NONFINITE, "actuator.u_min"},
        {"u_safe below a one-sided range", m_safe_below, CTL_ERR_SAFE_OUTPUT, "u_safe"},
        {"slew < 0", m_slew_neg, CTL_ERR_ACTUATOR, "actuator.slew_per_s"},
        {"unknown anti-windup", m_antiwindup, CTL_ERR_ACTUATOR, "actuator.antiwindup"},
        {"|u_safe| > u_max", m_safe, CTL_ERR_SAFE_OUTPUT, "u_safe"},
        {"Ts below the microsecond time base", m_ts_sub_us, CTL_ERR_PERIOD, "ts_s"},
        {"Ts beyond an hour", m_ts_huge, CTL_ERR_PERIOD, "ts_s"},
        {"a - delta overflows", m_omega_low, CTL_ERR_OMEGA_OVERFLOW, "f.lower[4]"},
        {"b + delta overflows", m_omega_high, CTL_ERR_OMEGA_OVERFLOW, "f.upper[4]"},
        {"sum of f bounds overflows", m_switch_sum, CTL_ERR_SWITCH_OVERFLOW, "d_f"},
        {"D_f sum / g_m overflows", m_switch_gain, CTL_ERR_SWITCH_OVERFLOW, "d_f"},
        {"D_g sum / g_m overflows", m_switch_gain_g, CTL_ERR_SWITCH_OVERFLOW, "d_g"},
        {"lambda^3 overflows (order 4)", m_lambda_pow, CTL_ERR_LAMBDA_OVERFLOW, "lambda"},
        {"slew step underflows to 0", m_slew_step, CTL_ERR_SLEW_STEP, "actuator.slew_per_s"},
        {"slew step overflows", m_slew_step_huge, CTL_ERR_SLEW_STEP, "actuator.slew_per_s"},
        {"g_m above the whole g box", m_gm_above_box, CTL_ERR_G_MIN_BOX, "g_m"},
        {"g_m 3e38, far above the g box", m_gm_huge, CTL_ERR_G_MIN_BOX, "g_m"},
        {"f bias -FLT_MAX", m_f_bias_min, CTL_ERR_UC_OVERFLOW, "f.lower[8]"},
        {"sum of |f| over Omega_delta overflows", m_f_sum_omega, CTL_ERR_F_HAT_OVERFLOW,
         "f.upper[5]"},
        {"K_S FLT_MAX", m_ks_max, CTL_ERR_UC_OVERFLOW, "k_s"},
        {"K_S FLT_MAX with S_LIM 1", m_ks_max_wide, CTL_ERR_UC_OVERFLOW, "k_s"},
        {"D 1e38", m_d_huge, CTL_ERR_UC_OVERFLOW, "d"},
        {"g Omega_delta 1e-40 from zero", m_g_near_zero, CTL_ERR_DEN_OVERFLOW, "g.lower[0]"},
        {"g box [-3.3e38, -1] with g_m 2e38", m_g_negative_far, CTL_ERR_DEN_OVERFLOW,
         "g.lower[0]"},
        {"two g weights up to 1.65e38", m_g_den, CTL_ERR_DEN_OVERFLOW, "g.upper[1]"},
        {"g Omega_delta 1e-39 from zero: the rate", m_g_rate_near_zero, CTL_ERR_RATE_OVERFLOW,
         "g.gamma[0]"},
        {"f rate in the band overflows", m_rate_f, CTL_ERR_RATE_OVERFLOW, "f.gamma[2]"},
        {"g rate in the band overflows", m_rate_g, CTL_ERR_RATE_OVERFLOW, "g.gamma[0]"},
        {"u_sw (19) at the largest |u_c| overflows", m_switch_at_uc, CTL_ERR_SWITCH_OVERFLOW,
         "d_g"},
        {"slew step 1e-12 at u_max 10", m_slew_resolution, CTL_ERR_SLEW_RESOLUTION,
         "actuator.slew_per_s"},
        {"slew step 4e-7 at u_max 10", m_slew_below_half_ulp, CTL_ERR_SLEW_RESOLUTION,
         "actuator.slew_per_s"},
        {"slew step 4e-4 at u_min -1e4", m_slew_resolution_umin, CTL_ERR_SLEW_RESOLUTION,
         "actuator.slew_per_s"},
    };
    for (unsigned i = 0U; i < sizeof cases / sizeof cases[0]; i++) {
        ctl_params_t p = base;
        ctl_t c;
        memset(&c, 0xA5, sizeof c);
        cases[i].mutate(&p);
        const ctl_status_t st = ctl_init(&c, &p);
        if (st != cases[i].expect) {
            fail_msg("%s: got %d (%s), expected %d (%s)", cases[i].what, (int)st,
                     ctl_status_str(st), (int)cases[i].expect, ctl_status_str(cases[i].expect));
        }
        ctl_where_t w;
        assert_int_equal(ctl_validate_at(&p, &w), cases[i].expect);
        char name[64];
        params_format_where(&w, name, sizeof name);
        if ((cases[i].where != NULL) && (strcmp(name, cases[i].where) != 0)) {
            fail_msg("%s: located at '%s', expected '%s'", cases[i].what, name, cases[i].where);
        }
        /* on error the controller is left untouched */
        const unsigned char *bytes = (const unsigned char *)&c;
        assert_int_equal(bytes[0], 0xA5);
        assert_int_equal(bytes[sizeof c - 1U], 0xA5);
        assert_string_not_equal(ctl_status_str(st), "unknown status");
    }
    assert_int_equal(ctl_init(NULL, &base), CTL_ERR_NULL);
    assert_int_equal(ctl_init(&ctl, NULL), CTL_ERR_NULL);
}

/* ---- every accepted set steps at rest and within |S| <= S_LIM ------------------------------ */

/* Where the validation's promise holds (ctl.h, ctl_validate_at): |S| <= S_LIM, k^T e = 0 and
 * y_d^(n) = 0, any state, any estimates in Omega_delta. The error sits in e alone (then
 * S = lambda^(n-1) e and k^T e = 0), or in e^(n-1) when lambda is 0 (then k = 0). */
static void reference_for(const ctl_params_t *p, const float x[], float s, float yd[])
{
    const unsigned n = p->order;
    for (unsigned i = 0U; i <= n; i++) {
        yd[i] = (i < n) ? x[i] : 0.0f;
    }
    if (p->lambda > 0.0f) {
        yd[0] = x[0] - s / powf(p->lambda, (float)(n - 1U));
    } else {
        yd[n - 1U] = x[n - 1U] - s;
    }
}

/* The estimates at one corner of Omega_delta (written in place, where a long adaptation could
 * have taken them): 0 theta0, 1 each at its end of largest magnitude (the largest |f_hat|)
 * with g at its end nearest zero (the largest C), 2 the other ends. */
static void put_estimates(ctl_t *c, unsigned corner)
{
    for (unsigned k = 0U; k < 2U; k++) {
        const ctl_net_params_t *np = (k == 0U) ? &c->p.f : &c->p.g;
        float *theta = (k == 0U) ? c->theta_f : c->theta_g;
        for (unsigned i = 0U; i <= (unsigned)np->n_neurons; i++) {
            const float lo = np->lower[i] - np->delta;
            const float hi = np->upper[i] + np->delta;
            const bool low_far = fabsf(lo) > fabsf(hi);
            const bool pick_low = (k == 0U) ? low_far : !low_far; /* g: nearest zero */
            theta[i] = (corner == 0U) ? np->theta0[i]
                          : (corner == 1U) ? (pick_low ? lo : hi) : (pick_low ? hi : lo);
        }
    }
}

/* Step an accepted set 4 periods at each state, each corner and each S in {0, +-S_LIM, and
 * just past +-S_LIM, where the paper's relay acts with the amplitude (19) bounded at the
 * largest |u_c|}; returns the number of steps rejected CTL_REJECT_NUMERIC (0 for a valid
 * set). */
static unsigned numeric_faults_in_region(const ctl_params_t *p, const char *what)
{
    static ctl_t c;
    const unsigned n = p->order;
    const float big = 1e4f; /* far from every centre: the regressors are near 0 */
    unsigned faults = 0U;
    uint64_t t_us = 0U;
    assert_int_equal(ctl_init(&c, p), CTL_OK);
    for (unsigned where = 0U; where < 3U; where++) {
        float x[CTL_MAX_ORDER] = {0.0f};
        for (unsigned j = 0U; j < n; j++) {
            const bool centre = (where == 1U) && (p->f.n_neurons > 0U);
            x[j] = (where == 2U) ? big : (centre ? p->f.centre[0][j] : 0.0f);
        }
        for (unsigned corner = 0U; corner < 3U; corner++) {
            for (int at = -2; at <= 2; at++) {
                float yd[CTL_MAX_ORDER + 1];
                const float past = ((at == -2) || (at == 2)) ? 1.001f : 0.999f;
                const float s = (float)((at > 0) - (at < 0)) * past * p->s_lim;
                reference_for(p, x, s, yd);
                for (unsigned k = 0U; k < 4U; k++) {
                    ctl_output_t o;
                    put_estimates(&c, corner);
                    t_us += 1000U;
                    const ctl_status_t st = ctl_step(&c, t_us, x, yd, &o);
                    if (st == CTL_REJECT_NUMERIC) {
                        if (faults == 0U) {
                            print_message("%s: CTL_REJECT_NUMERIC first at state %u, "
                                          "estimates %u, S %g\n",
                                          what, where, corner, (double)s);
                        }
                        faults++;
                    }
                }
            }
        }
    }
    return faults;
}

static void accepted_crafted_sets_step_in_the_region(void **state)
{
    (void)state;
    const struct {
        const char *what;
        mutate_fn mutate;
    } sets[] = {
        {"the paper's", NULL},
        /* the three: every step (or every step off S = 0) used to overflow */
        {"g_m 3e38 above the g box", m_gm_huge},
        {"f bias -FLT_MAX", m_f_bias_min},
        {"K_S FLT_MAX", m_ks_max},
        {"K_S FLT_MAX with S_LIM 1", m_ks_max_wide},
        {"D 1e38", m_d_huge},
        {"g Omega_delta 1e-40 from zero", m_g_near_zero},
        {"g Omega_delta 1e-39 from zero", m_g_rate_near_zero},
        {"g box [-3.3e38, -1] with g_m 2e38", m_g_negative_far},
        {"two g weights up to 1.65e38", m_g_den},
        {"g rate in the band", m_rate_g},
        {"f rate in the band", m_rate_f},
        {"u_sw at the largest |u_c|", m_switch_at_uc},
        /* accepted, near the bounds */
        {"K_S 1e37 without adaptation", m_ks_big_no_adapt},
        {"f bias -1e30", m_f_bias_big},
        {"g Omega_delta 1e-30 from zero", m_g_near_zero_ok},
        {"g gain 1e35 without adaptation", m_rate_g_no_adapt},
        {"g_m above the g box", m_gm_above_box}, /* steps, but no g of the box meets A1 */
    };
    unsigned accepted = 0U;
    unsigned overflowed = 0U;
    /* each in both switching modes, with the estimates frozen at a limit and adapting */
    for (unsigned i = 0U; i < sizeof sets / sizeof sets[0]; i++) {
        for (unsigned variant = 0U; variant < 4U; variant++) {
            ctl_params_t p = base;
            if (sets[i].mutate != NULL) {
                sets[i].mutate(&p);
            }
            p.switching_mode = ((variant & 1U) == 0U) ? CTL_SWITCHING_DISCRETE
                                                      : CTL_SWITCHING_PAPER;
            p.antiwindup = ((variant & 2U) == 0U) ? CTL_ANTIWINDUP_FREEZE : CTL_ANTIWINDUP_NONE;
            if (ctl_validate(&p) == CTL_OK) {
                accepted++;
                const unsigned faults = numeric_faults_in_region(&p, sets[i].what);
                if (faults != 0U) {
                    print_message("%s (%s mode, %s): accepted, but %u of 180 steps "
                                  "overflowed\n", sets[i].what,
                                  ((variant & 1U) == 0U) ? "discrete" : "paper",
                                  ((variant & 2U) == 0U) ? "freeze" : "no anti-windup", faults);
                    overflowed++;
                }
            }
        }
    }
    assert_int_equal(overflowed, 0);
    assert_int_equal(accepted, 20); /* the paper's and the 4 near the bounds, 4 ways each */
}

/* Every PARAMS.json of a folder loads (the loader runs ctl_validate) and steps in the region,
 * in both switching modes, with its own anti-windup policy and adapting without one. */
static unsigned corpus_folder_steps(const char *dir, const char *must_contain)
{
    unsigned loaded = 0U;
    DIR *d = opendir(dir);
    if (d == NULL) {
        fail_msg("%s: cannot list (run the tests from the repository root)", dir);
    }
    for (const struct dirent *e = readdir(d); e != NULL; e = readdir(d)) {
        const size_t len = strlen(e->d_name);
        if ((len < 5U) || (strcmp(e->d_name + len - 5U, ".json") != 0) ||
            (strstr(e->d_name, must_contain) == NULL)) {
            continue;
        }
        static app_config_t cfg;
        char path[512];
        char err[512] = "";
        (void)snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        if (!params_load_file(path, &cfg, err, sizeof err)) {
            fail_msg("%s", err);
        }
        loaded++;
        for (unsigned variant = 0U; variant < 4U; variant++) { /* as the crafted sets */
            ctl_params_t p = cfg.ctl;
            p.switching_mode = ((variant & 1U) == 0U) ? CTL_SWITCHING_DISCRETE
                                                      : CTL_SWITCHING_PAPER;
            p.antiwindup = ((variant & 2U) == 0U) ? cfg.ctl.antiwindup : CTL_ANTIWINDUP_NONE;
            if (numeric_faults_in_region(&p, path) != 0U) {
                fail_msg("%s (variant %u): accepted, but a step in the region overflowed", path,
                         variant);
            }
        }
    }
    (void)closedir(d);
    return loaded;
}

static void corpus_and_designs_step_in_the_region(void **state)
{
    (void)state;
    assert_true(corpus_folder_steps("tests/corpus/params/good", "") >= 10U);
    assert_true(corpus_folder_steps("host_sim/plants/designs", "_params") >= 7U);
    assert_true(corpus_folder_steps("host_sim/scenarios", "params") >= 1U);
}

/* The slew step must move the command where it is largest, and one that does is accepted. */
static void slew_step_at_the_float_resolution(void **state)
{
    (void)state;
    ctl_params_t p = base;
    p.slew_per_s = 1e-3f; /* 1e-6 per period: more than the spacing 9.5e-7 at 10 */
    p.u_safe = 10.0f;     /* the command starts at u_max */
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float x[2] = {0.0f, 0.0f};
    const float yd[3] = {-1.0f, 0.0f, 0.0f}; /* S = 10: u_c far below, the slew limit acts */
    ctl_output_t o;
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
    assert_true(o.u < 10.0f);
    /* 1e-12 per period (the figures): refused, it could never move u from 10 */
    p.slew_per_s = 1e-9f;
    ctl_where_t w;
    assert_int_equal(ctl_validate_at(&p, &w), CTL_ERR_SLEW_RESOLUTION);
    assert_string_equal(w.field, "actuator.slew_per_s");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(valid_configuration_is_accepted, setup),
        cmocka_unit_test_setup(each_rejected_configuration, setup),
        cmocka_unit_test_setup(accepted_crafted_sets_step_in_the_region, setup),
        cmocka_unit_test_setup(corpus_and_designs_step_in_the_region, setup),
        cmocka_unit_test_setup(slew_step_at_the_float_resolution, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
