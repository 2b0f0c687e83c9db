/** @file test_ctl.c @brief Controller (ctl.c): bad input, the safe output, anti-windup, the
 *  switching modes, counters, and the bounds of any accepted configuration (the validation
 *  codes are in test_ctl_validate.c). */
#include "test_common.h"

static ctl_params_t base;
static ctl_t ctl;

static int setup(void **state)
{
    (void)state;
    test_params_paper(&base);
    return 0;
}

static void orders_1_to_max_run(void **state)
{
    (void)state;
    for (uint8_t n = 1U; n <= (uint8_t)CTL_MAX_ORDER; n++) {
        ctl_params_t p = base;
        float x[CTL_MAX_ORDER] = {0};
        float yd[CTL_MAX_ORDER + 1] = {0};
        ctl_output_t o;
        p.order = n;
        for (unsigned i = 0U; i < 8U; i++) {
            for (unsigned j = 0U; j < n; j++) {
                p.f.sigma[i][j] = 1.0f;
            }
        }
        assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
        x[0] = 0.003f;
        assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
        /* S = lambda^(n-1) e for e = 0.003 and zero derivatives */
        assert_near(o.s, 0.003 * pow(10.0, (double)(n - 1U)), 1e-4 * pow(10.0, (double)n));
        assert_true(o.den >= p.g_m);
        assert_true(!isnan(o.u) && !isinf(o.u));
    }
}

/* A rejected sample used to take u from its last value to u_safe in one period (0.13 -> -2
 * with slew 500/s). Now: hold for safe_hold_periods, then to u_safe at the slew limit. */
static void the_safe_output_holds_then_moves_at_the_slew_limit(void **state)
{
    (void)state;
    ctl_params_t p = base;
    p.slew_per_s = 500.0f; /* 0.5 per period */
    p.u_safe = -2.0f;
    p.safe_hold_periods = 3U;
    p.switching = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    const float x[2] = {0.0f, -0.05f};
    const float bad[2] = {NAN, 0.0f};
    ctl_output_t o;
    uint64_t t = 1000U;
    for (unsigned k = 0U; k < 20U; k++, t += 1000U) { /* from -2 up to the law's command */
        assert_int_equal(ctl_step(&ctl, t, x, yd, &o), CTL_OK);
    }
    const float u0 = o.u;
    assert_true(u0 > 0.0f);
    for (unsigned k = 1U; k <= 3U; k++, t += 1000U) { /* held */
        assert_int_equal(ctl_step(&ctl, t, bad, yd, &o), CTL_REJECT_NONFINITE);
        assert_near(o.u, u0, 0.0f);
        assert_true((o.flags & CTL_FLAG_SAFE) != 0U);
        assert_true((o.flags & CTL_FLAG_SAFE_JUMP) == 0U);
    }
    float prev = u0;
    unsigned moves = 0U;
    while (prev > p.u_safe) { /* then down at 0.5 per period, never more */
        assert_int_equal(ctl_step(&ctl, t, bad, yd, &o), CTL_REJECT_NONFINITE);
        t += 1000U;
        assert_true(o.u < prev);
        assert_true(prev - o.u <= 0.5f + 1e-6f);
        prev = o.u;
        moves++;
        assert_true(moves < 100U);
    }
    assert_near(o.u, p.u_safe, 0.0f);
    assert_true(moves >= (unsigned)((u0 - p.u_safe) / 0.5f));
    /* the next accepted step starts its slew from where the safe output left u */
    assert_int_equal(ctl_step(&ctl, t, x, yd, &o), CTL_OK);
    assert_near(o.u, p.u_safe + 0.5f, 1e-6f);
}

/* An emergency stop may jump, and says so. */
static void safe_jump_goes_to_u_safe_at_once(void **state)
{
    (void)state;
    ctl_params_t p = base;
    p.slew_per_s = 500.0f;
    p.u_safe = -2.0f;
    p.safe_hold_periods = 3U; /* not waited for */
    p.safe_jump = true;
    p.switching = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    const float x[2] = {0.0f, -0.05f};
    const float bad[2] = {NAN, 0.0f};
    ctl_output_t o;
    for (uint64_t t = 1000U; t <= 20000U; t += 1000U) {
        assert_int_equal(ctl_step(&ctl, t, x, yd, &o), CTL_OK);
    }
    assert_int_equal(ctl_step(&ctl, 21000U, bad, yd, &o), CTL_REJECT_NONFINITE);
    assert_near(o.u, -2.0f, 0.0f);
    assert_true((o.flags & CTL_FLAG_SAFE_JUMP) != 0U);
    assert_int_equal(ctl_step(&ctl, 22000U, bad, yd, &o), CTL_REJECT_NONFINITE);
    assert_true((o.flags & CTL_FLAG_SAFE_JUMP) == 0U); /* already there */
}

static void nonfinite_inputs_never_reach_theta(void **state)
{
    (void)state;
    const float bad[] = {NAN, INFINITY, -INFINITY};
    assert_int_equal(ctl_init(&ctl, &base), CTL_OK);
    float x[2] = {0.3f, -0.2f};
    float yd[3] = {0.0f, 0.0f, 0.0f};
    ctl_output_t o;
    /* one good step moves u_prev away from u_safe */
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
    float th_f[CTL_MAX_THETA];
    memcpy(th_f, ctl.theta_f, sizeof th_f);
    const float th_g = ctl.theta_g[0];
    uint64_t t = 2000U;
    for (unsigned b = 0U; b < 3U; b++) {
        for (unsigned where = 0U; where < 5U; where++) {
            float xb[2] = {x[0], x[1]};
            float ydb[3] = {yd[0], yd[1], yd[2]};
            if (where < 2U) {
                xb[where] = bad[b];
            } else {
                ydb[where - 2U] = bad[b];
            }
            assert_int_equal(ctl_step(&ctl, t, xb, ydb, &o), CTL_REJECT_NONFINITE);
            t += 1000U;
            assert_near(o.u, base.u_safe, 0.0f);
            assert_true((o.flags & CTL_FLAG_SAFE) != 0U);
            assert_int_equal(o.status, CTL_REJECT_NONFINITE);
            assert_memory_equal(th_f, ctl.theta_f, sizeof th_f);
            assert_near(ctl.theta_g[0], th_g, 0.0f);
        }
    }
    assert_int_equal(ctl.count.rejected_nonfinite, 15);
    assert_int_equal(ctl.count.steps, 1);
    /* a good sample afterwards is accepted again */
    assert_int_equal(ctl_step(&ctl, t, x, yd, &o), CTL_OK);
}

static void time_must_increase(void **state)
{
    (void)state;
    assert_int_equal(ctl_init(&ctl, &base), CTL_OK);
    const float x[2] = {0.0f, 0.0f};
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    ctl_output_t o;
    assert_int_equal(ctl_step(&ctl, 5000U, x, yd, &o), CTL_OK);
    assert_int_equal(ctl_step(&ctl, 5000U, x, yd, &o), CTL_REJECT_TIME); /* repeated */
    assert_int_equal(ctl_step(&ctl, 4000U, x, yd, &o), CTL_REJECT_TIME); /* backwards */
    assert_near(o.u, base.u_safe, 0.0f);
    assert_int_equal(ctl_step(&ctl, 6000U, x, yd, &o), CTL_OK);
    assert_int_equal(ctl.count.rejected_time, 2);
}

static void overflow_goes_to_safe_output(void **state)
{
    (void)state;
    assert_int_equal(ctl_init(&ctl, &base), CTL_OK);
    const float x[2] = {3e38f, 3e38f}; /* finite, but S and u overflow */
    const float yd[3] = {-3e38f, -3e38f, 0.0f};
    ctl_output_t o;
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_REJECT_NUMERIC);
    assert_near(o.u, base.u_safe, 0.0f);
    assert_int_equal(ctl.count.numeric_faults, 1);
    assert_near(ctl.theta_g[0], base.g.theta0[0], 0.0f);
}

static void switching_flag_only_above_s_lim(void **state)
{
    (void)state;
    ctl_params_t p = base;
    p.adapt = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    ctl_output_t o;
    float x[2] = {0.0f, 0.05f}; /* S = 0.05 < S_LIM */
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
    assert_true((o.flags & CTL_FLAG_SWITCHING) == 0U);
    assert_near(o.u_sw, 0.0f, 0.0f);
    x[1] = 0.2f; /* S = 0.2 > S_LIM */
    assert_int_equal(ctl_step(&ctl, 2000U, x, yd, &o), CTL_OK);
    assert_true((o.flags & CTL_FLAG_SWITCHING) != 0U);
    assert_true(o.u_sw < 0.0f);
    assert_near(o.u_law, o.u_c + o.u_sw, 1e-5f);
    assert_int_equal(ctl.count.switching_steps, 1);
    /* switching disabled: never applied */
    p.switching = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
    assert_true((o.flags & CTL_FLAG_SWITCHING) == 0U);
    assert_near(o.u_law, o.u_c, 0.0f);
}

/* A step where the law asks for more than u_max, then one where it does not. */
static void run_saturating_pair(ctl_antiwindup_t policy, float *dth_sat, float *dth_free,
                                uint32_t *flags_sat, uint32_t *flags_free)
{
    ctl_params_t p = base;
    ctl_output_t o;
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    p.antiwindup = policy;
    p.switching = false;
    p.u_min = -1.0f;
    p.u_max = 1.0f;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float x_big[2] = {0.0f, -0.3f}; /* S = -0.3: u_c = 6 > u_max */
    float before = ctl.theta_g[0];
    assert_int_equal(ctl_step(&ctl, 1000U, x_big, yd, &o), CTL_OK);
    *flags_sat = o.flags;
    *dth_sat = ctl.theta_g[0] - before;
    const float x_small[2] = {0.0f, -0.02f}; /* S = -0.02: |u_c| < u_max */
    before = ctl.theta_g[0];
    assert_int_equal(ctl_step(&ctl, 2000U, x_small, yd, &o), CTL_OK);
    *flags_free = o.flags;
    *dth_free = ctl.theta_g[0] - before;
}

static void antiwindup_freezes_adaptation_while_limited(void **state)
{
    (void)state;
    float dsat = 0.0f;
    float dfree = 0.0f;
    uint32_t flags = 0U;
    uint32_t flags_free = 0U;
    run_saturating_pair(CTL_ANTIWINDUP_FREEZE, &dsat, &dfree, &flags, &flags_free);
    assert_true((flags_free & (CTL_FLAG_MAG_LIMIT | CTL_FLAG_FROZEN)) == 0U);
    assert_true((flags & CTL_FLAG_MAG_LIMIT) != 0U);
    assert_true((flags & CTL_FLAG_FROZEN) != 0U);
    assert_near(dsat, 0.0f, 0.0f);    /* held while saturated */
    assert_true(fabsf(dfree) > 0.0f); /* adapts again once free */
    assert_int_equal(ctl.count.frozen_steps, 1);
    assert_int_equal(ctl.count.mag_limited_steps, 1);
}

static void antiwindup_none_adapts_while_limited(void **state)
{
    (void)state;
    float dsat = 0.0f;
    float dfree = 0.0f;
    uint32_t flags = 0U;
    uint32_t flags_free = 0U;
    run_saturating_pair(CTL_ANTIWINDUP_NONE, &dsat, &dfree, &flags, &flags_free);
    assert_true((flags & CTL_FLAG_MAG_LIMIT) != 0U);
    assert_true((flags & CTL_FLAG_FROZEN) == 0U);
    assert_true(fabsf(dsat) > 0.0f);
    /* the windup the freeze policy prevents: theta_g adapted to a command that was never
     * applied, and now the small error saturates the actuator too */
    assert_true((flags_free & CTL_FLAG_MAG_LIMIT) != 0U);
    assert_int_equal(ctl.count.frozen_steps, 0);
}

/* |S| just above S_LIM: u_c is about 2 (inside u_max = 10 and the slew step), u_sw about 100
 * takes the command to u_max. One step under each policy: how far theta_f and theta_g move. */
static void one_switching_saturated_step(ctl_antiwindup_t policy, bool adapt, float *dth,
                                         uint32_t *flags)
{
    ctl_params_t p = base;
    ctl_output_t o;
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    const float x[2] = {0.0f, -0.11f};
    p.antiwindup = policy;
    p.adapt = adapt;
    p.switching_mode = CTL_SWITCHING_PAPER; /* the relay that saturates the actuator */
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float f0 = ctl.theta_f[8];
    const float g0 = ctl.theta_g[0];
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
    assert_true((o.flags & CTL_FLAG_SWITCHING) != 0U);
    assert_true((o.flags & CTL_FLAG_MAG_LIMIT) != 0U);
    assert_true(fabsf(o.u_c) < p.u_max);
    *dth = fabsf(ctl.theta_f[8] - f0) + fabsf(ctl.theta_g[0] - g0);
    *flags = o.flags;
}

/* freeze stops (17) whenever u_sw saturates the actuator, i.e. exactly while |S| > S_LIM;
 * uc keeps adapting, as none does, since u_c itself was applicable. */
static void a_saturation_from_u_sw_under_each_policy(void **state)
{
    (void)state;
    float d_freeze = 0.0f;
    float d_uc = 0.0f;
    float d_none = 0.0f;
    uint32_t f_freeze = 0U;
    uint32_t f_uc = 0U;
    uint32_t f_none = 0U;
    one_switching_saturated_step(CTL_ANTIWINDUP_FREEZE, true, &d_freeze, &f_freeze);
    assert_int_equal(ctl.count.frozen_steps, 1);
    one_switching_saturated_step(CTL_ANTIWINDUP_UC, true, &d_uc, &f_uc);
    assert_int_equal(ctl.count.frozen_steps, 0);
    one_switching_saturated_step(CTL_ANTIWINDUP_NONE, true, &d_none, &f_none);
    assert_near(d_freeze, 0.0f, 0.0f);
    assert_true((f_freeze & CTL_FLAG_FROZEN) != 0U);
    assert_true(d_uc > 0.0f);
    assert_true((f_uc & CTL_FLAG_FROZEN) == 0U);
    assert_near(d_uc, d_none, 0.0f);
    /* with adaptation off nothing is held, so nothing is flagged as held */
    one_switching_saturated_step(CTL_ANTIWINDUP_FREEZE, false, &d_freeze, &f_freeze);
    assert_true((f_freeze & CTL_FLAG_FROZEN) == 0U);
    assert_int_equal(ctl.count.frozen_steps, 0);
}

/* A second-order plant x'' = f + g u + d, Euler at Ts with 4 sub-steps, against a constant
 * disturbance far beyond D, the network fixed; peak |S| / S_LIM after 0.3 s, and the share
 * of periods in which u_sw changes sign (its np.sign, 0 included). */
static void pushed_plant(ctl_switching_mode_t mode, float *peak, float *sign_share,
                         float *tv_per_s)
{
    ctl_params_t p = base;
    ctl_output_t o;
    p.adapt = false;
    p.switching_mode = mode;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    double x1 = 0.0;
    double x2 = 0.0;
    float prev_sw = 0.0f;
    float prev_u = 0.0f;
    unsigned changes = 0U;
    double tv = 0.0;
    *peak = 0.0f;
    const unsigned steps = 1000U;
    for (unsigned k = 1U; k <= steps; k++) {
        const float x[2] = {(float)x1, (float)x2};
        const float yd[3] = {0.0f, 0.0f, 0.0f};
        assert_int_equal(ctl_step(&ctl, (uint64_t)k * 1000U, x, yd, &o), CTL_OK);
        for (unsigned sub = 0U; sub < 4U; sub++) {
            const double acc = -5.0 * x1 - 0.5 * x2 + 10.0 * (double)o.u + 60.0;
            x1 += 0.00025 * x2;
            x2 += 0.00025 * acc;
        }
        if (k > 300U) {
            *peak = fmaxf(*peak, fabsf(o.s) / p.s_lim);
            const float sw_sign = (o.u_sw > 0.0f) ? 1.0f : ((o.u_sw < 0.0f) ? -1.0f : 0.0f);
            const float prev_sign = (prev_sw > 0.0f) ? 1.0f : ((prev_sw < 0.0f) ? -1.0f : 0.0f);
            changes += (sw_sign > prev_sign) || (sw_sign < prev_sign) ? 1U : 0U;
            tv += fabs((double)o.u - (double)prev_u);
        }
        prev_sw = o.u_sw;
        prev_u = o.u;
    }
    *sign_share = (float)changes / (float)(steps - 300U);
    *tv_per_s = (float)(tv / 0.7);
}

/* The paper's relay overshoots S_LIM and chatters at the sample rate; the discrete action
 * holds |S| within 1.1 S_LIM with a smooth command. */
static void the_discrete_switching_action_holds_s_lim_without_chatter(void **state)
{
    (void)state;
    float peak_paper = 0.0f;
    float share_paper = 0.0f;
    float tv_paper = 0.0f;
    float peak_discrete = 0.0f;
    float share_discrete = 0.0f;
    float tv_discrete = 0.0f;
    pushed_plant(CTL_SWITCHING_PAPER, &peak_paper, &share_paper, &tv_paper);
    pushed_plant(CTL_SWITCHING_DISCRETE, &peak_discrete, &share_discrete, &tv_discrete);
    assert_true(peak_paper > 1.2f);
    assert_true(share_paper > 0.3f);
    assert_true(peak_discrete <= 1.1f);
    assert_true(share_discrete < 0.01f);
    assert_true(tv_discrete < 0.01f * tv_paper);
}

/* uc still holds the estimates when u_c itself is beyond u_max (the windup case). */
static void uc_policy_holds_when_u_c_itself_saturates(void **state)
{
    (void)state;
    float dsat = 0.0f;
    float dfree = 0.0f;
    uint32_t flags = 0U;
    uint32_t flags_free = 0U;
    run_saturating_pair(CTL_ANTIWINDUP_UC, &dsat, &dfree, &flags, &flags_free);
    assert_true((flags & CTL_FLAG_FROZEN) != 0U);
    assert_near(dsat, 0.0f, 0.0f);
    assert_true(fabsf(dfree) > 0.0f);
}

static void slew_limit_also_freezes(void **state)
{
    (void)state;
    ctl_params_t p = base;
    ctl_output_t o;
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    const float x[2] = {0.0f, -0.05f}; /* u_c ~ 1.0 */
    p.slew_per_s = 100.0f;             /* 0.1 per period */
    p.switching = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float before = ctl.theta_g[0];
    assert_int_equal(ctl_step(&ctl, 1000U, x, yd, &o), CTL_OK);
    assert_true((o.flags & CTL_FLAG_SLEW_LIMIT) != 0U);
    assert_true((o.flags & CTL_FLAG_FROZEN) != 0U);
    assert_near(o.u, 0.1f, 1e-6f);
    assert_near(ctl.theta_g[0], before, 0.0f);
}

static void large_adaptation_steps_are_clamped_and_counted(void **state)
{
    (void)state;
    ctl_params_t p = base;
    ctl_output_t o;
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    p.g.gamma[0] = 1e6f; /* far beyond the design check Ts gamma |tau| <= delta */
    p.u_min = -1000.0f;
    p.u_max = 1000.0f;
    p.switching = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    const float x[2] = {0.0f, -0.5f};
    uint64_t t = 1000U;
    for (unsigned k = 0U; k < 50U; k++) {
        assert_int_equal(ctl_step(&ctl, t, x, yd, &o), CTL_OK);
        t += 1000U;
        assert_true(ctl.theta_g[0] >= p.g.lower[0] - p.g.delta);
        assert_true(ctl.theta_g[0] <= p.g.upper[0] + p.g.delta);
        assert_true(o.den >= p.g_m);
    }
    assert_true(ctl.count.clamps_g > 0U);
}

static void no_adaptation_keeps_theta0(void **state)
{
    (void)state;
    ctl_params_t p = base;
    ctl_output_t o;
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    const float x[2] = {0.1f, -0.3f};
    p.adapt = false;
    assert_int_equal(ctl_init(&ctl, &p), CTL_OK);
    for (uint64_t k = 1U; k < 100U; k++) {
        (void)ctl_step(&ctl, k * 1000U, x, yd, &o);
    }
    assert_memory_equal(ctl.theta_f, p.f.theta0, sizeof(float) * 9U);
    assert_near(ctl.theta_g[0], p.g.theta0[0], 0.0f);
}

/* A random configuration around the paper's: order, gains, boxes (g of either sign), bands,
 * actuator limits and policy drawn on log scales. Not every draw is valid. */
static void random_params(ctl_params_t *p, uint32_t *rng)
{
    test_params_paper(p);
    p->order = (uint8_t)(1U + (unsigned)test_rand_uniform(rng, 0.0f, 3.999f));
    p->lambda = powf(10.0f, test_rand_uniform(rng, -3.0f, 3.0f));
    p->k_s = powf(10.0f, test_rand_uniform(rng, -3.0f, 4.0f));
    p->phi = powf(10.0f, test_rand_uniform(rng, -5.0f, 0.0f));
    p->s_lim = p->phi * powf(10.0f, test_rand_uniform(rng, 0.01f, 2.0f));
    p->g_m = powf(10.0f, test_rand_uniform(rng, -8.0f, 1.0f));
    p->d = powf(10.0f, test_rand_uniform(rng, -6.0f, 2.0f));
    p->d_f = powf(10.0f, test_rand_uniform(rng, -6.0f, 1.0f));
    p->d_g = powf(10.0f, test_rand_uniform(rng, -8.0f, 0.0f));
    p->u_max = powf(10.0f, test_rand_uniform(rng, -3.0f, 4.0f));
    p->u_min = -p->u_max;
    p->slew_per_s = powf(10.0f, test_rand_uniform(rng, -1.0f, 7.0f));
    p->antiwindup = (test_rand_uniform(rng, 0.0f, 1.0f) < 0.5f) ? CTL_ANTIWINDUP_NONE
                                                               : CTL_ANTIWINDUP_FREEZE;
    p->switching = test_rand_uniform(rng, 0.0f, 1.0f) < 0.7f;
    for (unsigned i = 0U; i < 8U; i++) {
        for (unsigned j = 2U; j < (unsigned)CTL_MAX_ORDER; j++) {
            p->f.centre[i][j] = p->f.centre[i][j - 2U];
            p->f.sigma[i][j] = p->f.sigma[i][j - 2U];
        }
    }
    const float fs = powf(10.0f, test_rand_uniform(rng, -2.0f, 3.0f));
    for (unsigned i = 0U; i < 9U; i++) {
        p->f.lower[i] *= fs;
        p->f.upper[i] *= fs;
        p->f.theta0[i] *= fs;
        p->f.gamma[i] = powf(10.0f, test_rand_uniform(rng, -2.0f, 6.0f));
    }
    p->f.delta = powf(10.0f, test_rand_uniform(rng, -4.0f, 3.0f));
    const float lo = powf(10.0f, test_rand_uniform(rng, -3.0f, 2.0f));
    const float hi = lo * powf(10.0f, test_rand_uniform(rng, 0.0f, 2.0f));
    const bool negative = test_rand_uniform(rng, 0.0f, 1.0f) < 0.5f;
    p->g.lower[0] = negative ? -hi : lo;
    p->g.upper[0] = negative ? -lo : hi;
    p->g.theta0[0] = 0.5f * (p->g.lower[0] + p->g.upper[0]);
    p->g.delta = lo * test_rand_uniform(rng, 0.001f, 1.2f); /* past 1: rejected (A7) */
    p->g.gamma[0] = powf(10.0f, test_rand_uniform(rng, -2.0f, 6.0f));
}

/* Property: for any configuration ctl_init() accepts and any states and references (large,
 * abrupt, far from the reference), every step gives a finite |u| <= u_max, den >= g_m, and
 * every estimate inside Omega_delta = [a - delta, b + delta]. */
static void any_accepted_configuration_keeps_its_bounds(void **state)
{
    (void)state;
    uint32_t rng = 77U;
    unsigned accepted = 0U;
    unsigned clamped = 0U;
    for (unsigned k = 0U; k < 3000U; k++) {
        ctl_params_t p;
        random_params(&p, &rng);
        if (ctl_init(&ctl, &p) != CTL_OK) {
            continue;
        }
        accepted++;
        for (uint64_t step = 1U; step <= 60U; step++) {
            float x[CTL_MAX_ORDER];
            float yd[CTL_MAX_ORDER + 1];
            const float scale = powf(10.0f, test_rand_uniform(&rng, -3.0f, 2.0f));
            for (unsigned i = 0U; i < (unsigned)CTL_MAX_ORDER; i++) {
                x[i] = scale * test_rand_uniform(&rng, -1.0f, 1.0f);
            }
            for (unsigned i = 0U; i <= (unsigned)CTL_MAX_ORDER; i++) {
                yd[i] = scale * test_rand_uniform(&rng, -1.0f, 1.0f);
            }
            ctl_output_t o;
            (void)ctl_step(&ctl, step * 1000U, x, yd, &o);
            if (!(isfinite(o.u) && (fabsf(o.u) <= p.u_max))) {
                fail_msg("config %u step %u: u = %g, u_max %g", k, (unsigned)step, (double)o.u,
                         (double)p.u_max);
            }
            if ((o.status == CTL_OK) && !(o.den >= p.g_m)) {
                fail_msg("config %u step %u: den %g < g_m %g", k, (unsigned)step,
                         (double)o.den, (double)p.g_m);
            }
            for (unsigned i = 0U; i < 9U; i++) {
                assert_true(ctl.theta_f[i] >= p.f.lower[i] - p.f.delta);
                assert_true(ctl.theta_f[i] <= p.f.upper[i] + p.f.delta);
            }
            assert_true(ctl.theta_g[0] >= p.g.lower[0] - p.g.delta);
            assert_true(ctl.theta_g[0] <= p.g.upper[0] + p.g.delta);
        }
        clamped += (ctl.count.clamps_f + ctl.count.clamps_g > 0U) ? 1U : 0U;
    }
    /* the draws do reach both accepted configurations and the Omega_delta safety clamp */
    assert_true(accepted > 1000U);
    assert_true(clamped > 50U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(any_accepted_configuration_keeps_its_bounds, setup),
        cmocka_unit_test_setup(orders_1_to_max_run, setup),
        cmocka_unit_test_setup(nonfinite_inputs_never_reach_theta, setup),
        cmocka_unit_test_setup(the_safe_output_holds_then_moves_at_the_slew_limit, setup),
        cmocka_unit_test_setup(safe_jump_goes_to_u_safe_at_once, setup),
        cmocka_unit_test_setup(time_must_increase, setup),
        cmocka_unit_test_setup(overflow_goes_to_safe_output, setup),
        cmocka_unit_test_setup(switching_flag_only_above_s_lim, setup),
        cmocka_unit_test_setup(antiwindup_freezes_adaptation_while_limited, setup),
        cmocka_unit_test_setup(antiwindup_none_adapts_while_limited, setup),
        cmocka_unit_test_setup(a_saturation_from_u_sw_under_each_policy, setup),
        cmocka_unit_test_setup(uc_policy_holds_when_u_c_itself_saturates, setup),
        cmocka_unit_test_setup(the_discrete_switching_action_holds_s_lim_without_chatter, setup),
        cmocka_unit_test_setup(slew_limit_also_freezes, setup),
        cmocka_unit_test_setup(large_adaptation_steps_are_clamped_and_counted, setup),
        cmocka_unit_test_setup(no_adaptation_keeps_theta0, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
