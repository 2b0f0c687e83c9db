/** @file test_ctl_validate.c @brief Controller validation (ctl_validate.c): the accepted
 *  configuration, every rejection code with the field it names, and ctl_init() leaving the
 *  controller untouched on error. */
#include "test_common.h"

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(valid_configuration_is_accepted, setup),
        cmocka_unit_test_setup(each_rejected_configuration, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
