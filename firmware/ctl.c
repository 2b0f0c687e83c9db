/** @file ctl.c @brief Theorem 1 controller: validation, init and the per-period step. */
#include "ctl.h"

#include <math.h>
#include <stddef.h>

#include "ctl_math.h"
#include "law.h"
#include "projection.h"

/* ---- validation -------------------------------------------------------------------------- */

static bool net_params_finite(const ctl_net_params_t *np, unsigned order)
{
    const unsigned h = np->n_neurons;
    bool ok = ctl_is_finite(np->delta);
    for (unsigned i = 0U; ok && (i < h); i++) {
        ok = ctl_all_finite(np->centre[i], order) && ctl_all_finite(np->sigma[i], order);
    }
    return ok && ctl_all_finite(np->theta0, h + 1U) && ctl_all_finite(np->lower, h + 1U) &&
           ctl_all_finite(np->upper, h + 1U) && ctl_all_finite(np->gamma, h + 1U);
}

static bool scalars_finite(const ctl_params_t *p)
{
    const float v[] = {p->ts_s, p->lambda, p->k_s, p->phi,  p->s_lim,      p->g_m,
                       p->d,    p->d_f,    p->d_g, p->u_max, p->slew_per_s, p->u_safe};
    return ctl_all_finite(v, sizeof v / sizeof v[0]);
}

static ctl_status_t validate_widths(const ctl_net_params_t *np, unsigned order)
{
    ctl_status_t st = CTL_OK;
    for (unsigned i = 0U; (st == CTL_OK) && (i < (unsigned)np->n_neurons); i++) {
        for (unsigned j = 0U; j < order; j++) {
            const float s = np->sigma[i][j];
            if (!(s > 0.0f) || !ctl_is_finite(1.0f / s)) {
                st = CTL_ERR_WIDTH;
            }
        }
    }
    return st;
}

static ctl_status_t validate_box(const ctl_net_params_t *np)
{
    ctl_status_t st = CTL_OK;
    const unsigned size = (unsigned)np->n_neurons + 1U;
    for (unsigned i = 0U; i < size; i++) {
        const bool ordered = np->lower[i] <= np->upper[i];
        const bool inside = (np->theta0[i] >= np->lower[i]) && (np->theta0[i] <= np->upper[i]);
        if (!ordered || !inside) {
            st = CTL_ERR_BOX;
        }
    }
    if ((st == CTL_OK) && !(np->delta > 0.0f)) {
        st = CTL_ERR_DELTA;
    }
    for (unsigned i = 0U; (st == CTL_OK) && (i < size); i++) {
        if (!(np->gamma[i] > 0.0f)) {
            st = CTL_ERR_GAMMA;
        }
    }
    return st;
}

/* (A7) with the discrete-time band: every g parameter keeps one sign over Omega_delta */
static ctl_status_t validate_g_sign(const ctl_net_params_t *np)
{
    ctl_status_t st = CTL_OK;
    const unsigned size = (unsigned)np->n_neurons + 1U;
    for (unsigned i = 0U; i < size; i++) {
        const bool positive = (np->lower[i] - np->delta) > 0.0f;
        const bool negative = (np->upper[i] + np->delta) < 0.0f;
        if (!positive && !negative) {
            st = CTL_ERR_G_BOX_ZERO;
        }
    }
    return st;
}

static ctl_status_t validate_scalars(const ctl_params_t *p)
{
    ctl_status_t st = CTL_OK;
    if ((p->order < 1U) || (p->order > (uint8_t)CTL_MAX_ORDER)) {
        st = CTL_ERR_ORDER;
    } else if (!scalars_finite(p)) {
        st = CTL_ERR_NONFINITE;
    } else if (!(p->ts_s > 0.0f)) {
        st = CTL_ERR_PERIOD;
    } else if (!(p->lambda >= 0.0f) || !(p->k_s > 0.0f)) {
        st = CTL_ERR_GAIN;
    } else if (!(p->phi > 0.0f)) {
        st = CTL_ERR_PHI;
    } else if (!(p->s_lim > p->phi)) {
        st = CTL_ERR_S_LIM;
    } else if (!(p->g_m > 0.0f)) {
        st = CTL_ERR_G_MIN;
    } else if (!(p->d >= 0.0f) || !(p->d_f >= 0.0f) || !(p->d_g >= 0.0f)) {
        st = CTL_ERR_BOUND;
    } else {
        /* scalars fine */
    }
    return st;
}

static ctl_status_t validate_actuator(const ctl_params_t *p)
{
    ctl_status_t st = CTL_OK;
    const bool known = (p->antiwindup == CTL_ANTIWINDUP_FREEZE) ||
                       (p->antiwindup == CTL_ANTIWINDUP_NONE);
    if (!(p->u_max > 0.0f) || !(p->slew_per_s > 0.0f) || !known) {
        st = CTL_ERR_ACTUATOR;
    } else if (fabsf(p->u_safe) > p->u_max) {
        st = CTL_ERR_SAFE_OUTPUT;
    } else {
        /* actuator fine */
    }
    return st;
}

ctl_status_t ctl_validate(const ctl_params_t *p)
{
    ctl_status_t st = CTL_OK;
    if (p == NULL) {
        st = CTL_ERR_NULL;
    } else {
        st = validate_scalars(p);
        if ((st == CTL_OK) && ((p->f.n_neurons > (uint8_t)CTL_MAX_NEURONS) ||
                               (p->g.n_neurons > (uint8_t)CTL_MAX_NEURONS))) {
            st = CTL_ERR_NEURONS;
        }
        if ((st == CTL_OK) &&
            (!net_params_finite(&p->f, p->order) || !net_params_finite(&p->g, p->order))) {
            st = CTL_ERR_NONFINITE;
        }
        if (st == CTL_OK) {
            st = validate_widths(&p->f, p->order);
        }
        if (st == CTL_OK) {
            st = validate_widths(&p->g, p->order);
        }
        if (st == CTL_OK) {
            st = validate_box(&p->f);
        }
        if (st == CTL_OK) {
            st = validate_box(&p->g);
        }
        if (st == CTL_OK) {
            st = validate_g_sign(&p->g);
        }
        if (st == CTL_OK) {
            st = validate_actuator(p);
        }
    }
    return st;
}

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
        c->t_prev_us = 0U;
        c->started = false;
        c->count = zero;
    }
    return st;
}

/* ---- step -------------------------------------------------------------------------------- */

void ctl_force_output(ctl_t *c, float u)
{
    c->u_prev = ctl_clampf(ctl_is_finite(u) ? u : c->p.u_safe, -c->p.u_max, c->p.u_max);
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
    out->u = c->p.u_safe;
    out->u_law = c->p.u_safe;
    out->u_c = 0.0f;
    out->u_sw = 0.0f;
    out->s = 0.0f;
    out->s_delta = 0.0f;
    out->f_hat = 0.0f;
    out->den = 0.0f;
    out->flags = CTL_FLAG_SAFE;
    out->status = why;
    c->u_prev = c->p.u_safe;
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
    const actuator_limits_t limits = {c->p.u_max, c->p.slew_per_s};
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
    out->den = control_denominator(c->theta_g, xi_g, corr, ng);
    out->u_c = adaptive_control(out->f_hat, out->s, metric_kte(&c->metric, e), yd[n], out->den,
                                c->p.k_s, c->p.d, c->p.phi);
    const float u_sw = switching_control(out->u_c, out->s, c->p.phi, c->sum_mf, c->sum_mg,
                                         c->p.d_f, c->p.d_g, c->p.g_m);
    out->u_law = switched_control(out->u_c, u_sw, out->s, c->p.s_lim, c->p.switching,
                                  &sw_active);
    out->u_sw = sw_active ? u_sw : 0.0f;
    if (!ctl_is_finite(out->u_law) || !ctl_is_finite(out->s)) {
        return reject(c, CTL_REJECT_NUMERIC, out);
    }

    act = actuator_limit(&limits, out->u_law, c->u_prev, c->p.ts_s);
    flags |= sw_active ? CTL_FLAG_SWITCHING : 0U;
    flags |= act.mag_limited ? CTL_FLAG_MAG_LIMIT : 0U;
    flags |= act.slew_limited ? CTL_FLAG_SLEW_LIMIT : 0U;
    const bool limited = act.mag_limited || act.slew_limited;
    const bool frozen = limited && (c->p.antiwindup == CTL_ANTIWINDUP_FREEZE);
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
    c->t_prev_us = t_us;
    c->started = true;
    out->u = act.u;
    out->flags = flags;
    out->status = CTL_OK;
    return CTL_OK;
}

const char *ctl_status_str(ctl_status_t status)
{
    const char *s = "unknown status";
    switch (status) {
    case CTL_OK: s = "ok"; break;
    case CTL_ERR_NULL: s = "NULL argument"; break;
    case CTL_ERR_NONFINITE: s = "a parameter is NaN or infinite"; break;
    case CTL_ERR_ORDER: s = "order outside 1..CTL_MAX_ORDER"; break;
    case CTL_ERR_PERIOD: s = "period ts_s must be > 0"; break;
    case CTL_ERR_GAIN: s = "lambda must be >= 0 and k_s > 0"; break;
    case CTL_ERR_PHI: s = "phi must be > 0"; break;
    case CTL_ERR_S_LIM: s = "s_lim must be > phi"; break;
    case CTL_ERR_G_MIN: s = "g_m must be > 0"; break;
    case CTL_ERR_BOUND: s = "d, d_f and d_g must be >= 0"; break;
    case CTL_ERR_NEURONS: s = "a network has more than CTL_MAX_NEURONS neurons"; break;
    case CTL_ERR_WIDTH: s = "a width sigma is not > 0 (or too small)"; break;
    case CTL_ERR_BOX: s = "a box has lower > upper or theta0 outside [lower, upper]"; break;
    case CTL_ERR_DELTA: s = "projection band delta must be > 0"; break;
    case CTL_ERR_GAMMA: s = "adaptation gains gamma must be > 0"; break;
    case CTL_ERR_G_BOX_ZERO: s = "a g box widened by delta contains zero"; break;
    case CTL_ERR_ACTUATOR: s = "actuator u_max and slew_per_s must be > 0"; break;
    case CTL_ERR_SAFE_OUTPUT: s = "|u_safe| must be <= u_max"; break;
    case CTL_REJECT_NONFINITE: s = "input rejected: NaN or Inf in x or yd"; break;
    case CTL_REJECT_TIME: s = "input rejected: time not after the previous sample"; break;
    case CTL_REJECT_NUMERIC: s = "step rejected: law overflowed"; break;
    default: break;
    }
    return s;
}
