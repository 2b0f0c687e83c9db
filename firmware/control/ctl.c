/**
 * @file ctl.c
 * @brief Theorem 1 controller: init, the per-period step, the adaptation (17), the
 *        anti-windup decision, the discrete switching action and the safe output, see ctl.h.
 *        The validation that ctl_init() runs is in ctl_validate.c.
 */
#include "ctl.h"

#include <stddef.h>

#include "ctl_math.h"
#include "law.h"
#include "projection.h"

/* ---- init -------------------------------------------------------------------------------- */

static void net_shape_init(rbf_net_t *net, const ctl_net_params_t *np, uint8_t order)
{
    net->n_inputs = order;
    net->n_neurons = np->n_neurons;
    for (unsigned i = 0U; i < (unsigned)CTL_MAX_NEURONS; i++) {
        for (unsigned j = 0U; j < (unsigned)CTL_MAX_ORDER; j++) {
            const bool used = (i < (unsigned)np->n_neurons) && (j < (unsigned)order);
            net->centre[i][j] = used ? np->centre[i][j] : 0.0f;
            net->inv_width[i][j] = used ? (1.0f / np->sigma[i][j]) : 0.0f;
        }
    }
}

ctl_status_t ctl_init(ctl_t *c, const ctl_params_t *p)
{
    ctl_status_t st = (c == NULL) ? CTL_ERR_NULL : ctl_validate(p);
    if (st == CTL_OK) {
        const ctl_counters_t zero = {0U, 0U, 0U, 0U, 0U, 0U, 0U, 0U, 0U, 0U};
        c->p = *p;
        metric_coeffs_init(&c->metric, p->order, p->lambda);
        net_shape_init(&c->net_f, &p->f, p->order);
        net_shape_init(&c->net_g, &p->g, p->order);
        c->sum_mf = parameter_bound_sum(p->f.lower, p->f.upper, rbf_size(&c->net_f));
        c->sum_mg = parameter_bound_sum(p->g.lower, p->g.upper, rbf_size(&c->net_g));
        for (unsigned i = 0U; i < (unsigned)CTL_MAX_THETA; i++) {
            c->theta_f[i] = (i < rbf_size(&c->net_f)) ? p->f.theta0[i] : 0.0f;
            c->theta_g[i] = (i < rbf_size(&c->net_g)) ? p->g.theta0[i] : 0.0f;
        }
        c->u_prev = p->u_safe;
        c->safe_periods = 0U;
        c->sw_s_prev = 0.0f;
        c->sw_model_prev = 0.0f;
        c->sw_v_prev = 0.0f;
        c->sw_valid = false;
        c->t_prev_us = 0U;
        c->started = false;
        c->count = zero;
    }
    return st;
}

/* ---- step -------------------------------------------------------------------------------- */

/* A command that is not the law's (the one held, or u_safe to move to) through the actuator
 * limits from the last applied one: within [u_min, u_max] also after a retune narrowed it;
 * CTL_FLAG_MAG_LIMIT when the range moved it, CTL_FLAG_JUMP when by more than a slew step. */
static float limited_from_last(ctl_t *c, float u_cmd, uint32_t *flags)
{
    const actuator_limits_t limits = {c->p.u_min, c->p.u_max, c->p.slew_per_s};
    const actuator_output_t act = actuator_limit(&limits, u_cmd, c->u_prev, c->p.ts_s);
    *flags |= act.mag_limited ? CTL_FLAG_MAG_LIMIT : 0U;
    *flags |= act.jumped ? CTL_FLAG_JUMP : 0U;
    c->u_prev = act.u;
    return act.u;
}

float ctl_safe_step(ctl_t *c, uint32_t *flags)
{
    uint32_t f = CTL_FLAG_SAFE;
    float u = c->u_prev;
    c->safe_periods += (c->safe_periods < UINT32_MAX) ? 1U : 0U;
    if (c->p.safe_jump) { /* u_safe is within [u_min, u_max] (ctl_validate) */
        f |= (u < c->p.u_safe) || (u > c->p.u_safe) ? CTL_FLAG_JUMP : 0U;
        u = c->p.u_safe;
        c->u_prev = u;
    } else if (c->safe_periods > (uint32_t)c->p.safe_hold_periods) {
        u = limited_from_last(c, c->p.u_safe, &f); /* towards u_safe at the slew limit */
    } else {
        u = limited_from_last(c, u, &f); /* holding the last applied command */
    }
    if (flags != NULL) {
        *flags = f;
    }
    return u;
}

float ctl_hold(ctl_t *c, uint32_t *flags)
{
    uint32_t f = 0U;
    const float u = limited_from_last(c, c->u_prev, &f);
    if (flags != NULL) {
        *flags = f;
    }
    return u;
}

unsigned ctl_theta_f_size(const ctl_t *c)
{
    return rbf_size(&c->net_f);
}

unsigned ctl_theta_g_size(const ctl_t *c)
{
    return rbf_size(&c->net_g);
}

static ctl_status_t reject(ctl_t *c, ctl_status_t why, ctl_output_t *out)
{
    uint32_t flags = 0U;
    out->u = ctl_safe_step(c, &flags);
    out->u_law = out->u;
    out->u_c = 0.0f;
    out->u_sw = 0.0f;
    out->s = 0.0f;
    out->s_delta = 0.0f;
    out->f_hat = 0.0f;
    out->den = 0.0f;
    out->flags = flags;
    out->status = why;
    c->sw_valid = false; /* the next mismatch estimate would span the gap */
    if (why == CTL_REJECT_NONFINITE) {
        c->count.rejected_nonfinite++;
    } else if (why == CTL_REJECT_TIME) {
        c->count.rejected_time++;
    } else {
        c->count.numeric_faults++;
    }
    return why;
}

/*
 * Adaptation (17), forward Euler at Ts:
 * theta_f' = Proj(S_Delta, theta_f, xi_f),  theta_g' = Proj(S_Delta, theta_g, (xi_g + C) u_c).
 * Returns false (and changes nothing) when a rate is not finite.
 */
static bool adaptation_step(ctl_t *c, float s_delta, float u_c, const float xi_f[],
                            const float xi_g[], const float corr[], uint32_t *flags)
{
    const unsigned nf = rbf_size(&c->net_f);
    const unsigned ng = rbf_size(&c->net_g);
    float tau_f[CTL_MAX_THETA];
    float tau_g[CTL_MAX_THETA];
    bool ok = true;
    for (unsigned i = 0U; i < nf; i++) {
        tau_f[i] = c->p.f.gamma[i] * s_delta * xi_f[i];
    }
    for (unsigned i = 0U; i < ng; i++) {
        tau_g[i] = c->p.g.gamma[i] * s_delta * (xi_g[i] + corr[i]) * u_c;
    }
    ok = ctl_all_finite(tau_f, nf) && ctl_all_finite(tau_g, ng);
    if (ok) {
        const unsigned cf = projection_euler_step(c->theta_f, tau_f, c->p.f.lower, c->p.f.upper,
                                                  c->p.f.delta, nf, c->p.ts_s);
        const unsigned cg = projection_euler_step(c->theta_g, tau_g, c->p.g.lower, c->p.g.upper,
                                                  c->p.g.delta, ng, c->p.ts_s);
        c->count.clamps_f += (uint32_t)cf;
        c->count.clamps_g += (uint32_t)cg;
        if ((cf + cg) > 0U) {
            *flags |= CTL_FLAG_CLAMPED;
        }
    }
    return ok;
}

/* The anti-windup policy: whether this period's adaptation is held. FREEZE: whenever a limit
 * changed the command. UC: only when the adaptive term u_c itself is beyond a limit, so that
 * a saturation caused by u_sw (or the slew limit on u_sw's step) does not stop (17). */
static bool adaptation_held(const ctl_t *c, const actuator_output_t *act, float u_c)
{
    bool held = false;
    if (c->p.antiwindup == CTL_ANTIWINDUP_FREEZE) {
        held = act->mag_limited || act->slew_limited;
    } else if (c->p.antiwindup == CTL_ANTIWINDUP_UC) {
        const actuator_limits_t limits = {c->p.u_min, c->p.u_max, c->p.slew_per_s};
        const actuator_output_t alone =
            actuator_limit(&limits, c->p.input_sign * u_c, c->u_prev, c->p.ts_s);
        held = alone.mag_limited || alone.slew_limited;
    } else {
        /* CTL_ANTIWINDUP_NONE: adapt as the paper does */
    }
    return held;
}

/* The discrete mode's switching term: the mismatch of the last period, the predicted S and
 * the action towards the aim, S_LIM less a tenth of the band between Phi and S_LIM. */
static float discrete_action(const ctl_t *c, float s, float u_c, float model, bool *active)
{
    const float delta = c->sw_valid ? mismatch_estimate(s, c->sw_s_prev, c->sw_model_prev,
                                                        c->sw_v_prev, c->sum_mg, c->p.ts_s)
                                    : 0.0f;
    const float pred = predicted_metric(s, model, delta, c->p.ts_s);
    const float aim = c->p.s_lim - 0.1f * (c->p.s_lim - c->p.phi);
    const float amplitude = switching_amplitude(u_c, c->sum_mf, c->sum_mg, c->p.d_f, c->p.d_g,
                                                c->p.g_m);
    float u_sw = discrete_switching(pred, aim, c->p.ts_s, c->sum_mg, amplitude, active);
    *active = *active && c->p.switching;
    if (!*active) {
        u_sw = 0.0f;
    }
    return u_sw;
}

static bool inputs_finite(const ctl_t *c, const float x[], const float yd[])
{
    const unsigned n = c->p.order;
    return ctl_all_finite(x, n) && ctl_all_finite(yd, n + 1U);
}

ctl_status_t ctl_step(ctl_t *c, uint64_t t_us, const float x[], const float yd[],
                      ctl_output_t *out)
{
    const unsigned n = c->p.order;
    const unsigned nf = rbf_size(&c->net_f);
    const unsigned ng = rbf_size(&c->net_g);
    float e[CTL_MAX_ORDER];
    float xi_f[CTL_MAX_THETA];
    float xi_g[CTL_MAX_THETA];
    float corr[CTL_MAX_THETA];
    bool sw_active = false;
    actuator_output_t act;
    const actuator_limits_t limits = {c->p.u_min, c->p.u_max, c->p.slew_per_s};
    uint32_t flags = 0U;

    if (!inputs_finite(c, x, yd)) {
        return reject(c, CTL_REJECT_NONFINITE, out);
    }
    if (c->started && (t_us <= c->t_prev_us)) {
        return reject(c, CTL_REJECT_TIME, out);
    }

    tracking_errors(&c->metric, x, yd, e);
    out->s = tracking_metric(&c->metric, e);
    out->s_delta = boundary_layer_metric(out->s, c->p.phi);
    rbf_regressor(&c->net_f, x, xi_f);
    rbf_regressor(&c->net_g, x, xi_g);
    out->f_hat = rbf_dot(c->theta_f, xi_f, nf);
    correction_vector(c->theta_g, xi_g, c->p.g_m, ng, corr);
    out->den = control_denominator(c->theta_g, xi_g, c->p.g_m, ng);
    out->u_c = adaptive_control(out->f_hat, out->s, metric_kte(&c->metric, e), yd[n], out->den,
                                c->p.k_s, c->p.d, c->p.phi);
    const float model = -c->p.k_s * out->s - c->p.d * ctl_sat(out->s / c->p.phi);
    float u_sw = 0.0f;
    if (c->p.switching_mode == CTL_SWITCHING_PAPER) {
        u_sw = switching_control(out->u_c, out->s, c->p.phi, c->sum_mf, c->sum_mg, c->p.d_f,
                                 c->p.d_g, c->p.g_m);
        out->u_law = switched_control(out->u_c, u_sw, out->s, c->p.s_lim, c->p.switching,
                                      &sw_active);
    } else {
        u_sw = discrete_action(c, out->s, out->u_c, model, &sw_active);
        out->u_law = sw_active ? (out->u_c + u_sw) : out->u_c;
    }
    out->u_sw = sw_active ? u_sw : 0.0f;
    out->u_law *= c->p.input_sign; /* the law's input sign*u has the gain sign*g > 0 */
    if (!ctl_is_finite(out->u_law) || !ctl_is_finite(out->s)) {
        return reject(c, CTL_REJECT_NUMERIC, out);
    }

    act = actuator_limit(&limits, out->u_law, c->u_prev, c->p.ts_s);
    flags |= sw_active ? CTL_FLAG_SWITCHING : 0U;
    flags |= act.mag_limited ? CTL_FLAG_MAG_LIMIT : 0U;
    flags |= act.slew_limited ? CTL_FLAG_SLEW_LIMIT : 0U;
    flags |= act.jumped ? CTL_FLAG_JUMP : 0U; /* a range retuned under the last command */
    const bool frozen = c->p.adapt && adaptation_held(c, &act, out->u_c);
    if (frozen) {
        flags |= CTL_FLAG_FROZEN;
        c->count.frozen_steps++;
    }
    if (c->p.adapt && !frozen) {
        if (!adaptation_step(c, out->s_delta, out->u_c, xi_f, xi_g, corr, &flags)) {
            return reject(c, CTL_REJECT_NUMERIC, out);
        }
    }

    c->count.steps++;
    c->count.switching_steps += sw_active ? 1U : 0U;
    c->count.mag_limited_steps += act.mag_limited ? 1U : 0U;
    c->count.slew_limited_steps += act.slew_limited ? 1U : 0U;
    c->u_prev = act.u;
    c->safe_periods = 0U;
    c->sw_s_prev = out->s;
    c->sw_model_prev = model;
    c->sw_v_prev = (c->p.input_sign * act.u) - out->u_c; /* in the law's input */
    c->sw_valid = true;
    c->t_prev_us = t_us;
    c->started = true;
    out->u = act.u;
    out->flags = flags;
    out->status = CTL_OK;
    return CTL_OK;
}
