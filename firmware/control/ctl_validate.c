/**
 * @file ctl_validate.c
 * @brief Theorem 1 controller: validation of a ctl_params_t (ctl_validate_at, ctl_validate)
 *        and the text of the status codes (ctl_status_str), see ctl.h.
 */
#include "ctl.h"

#include <float.h>
#include <math.h>
#include <stddef.h>

#include "ctl_math.h"
#include "law.h"

/* ---- validation -------------------------------------------------------------------------- */

/* Record where the first fault was found; returns st so that checks chain. */
static ctl_status_t found(ctl_where_t *w, ctl_status_t st, char net, const char *field,
                          int index, int col)
{
    if (w != NULL) {
        w->net = net;
        w->field = field;
        w->index = index;
        w->col = col;
    }
    return st;
}

/* First non-finite entry of v, or -1. */
static int first_nonfinite(const float v[], unsigned count)
{
    int at = -1;
    for (unsigned i = 0U; (at < 0) && (i < count); i++) {
        at = ctl_is_finite(v[i]) ? -1 : (int)i;
    }
    return at;
}

/* The per-weight vectors of a network, in the order they are checked (a table of names,
 * not of pointers, so that no table sits on the stack of the control tick's retune check). */
static const char *const net_vector_names[4] = {"theta0", "lower", "upper", "gamma"};

static const float *net_vector(const ctl_net_params_t *np, unsigned k)
{
    const float *v = np->gamma;
    if (k == 0U) {
        v = np->theta0;
    } else if (k == 1U) {
        v = np->lower;
    } else if (k == 2U) {
        v = np->upper;
    } else {
        /* gamma */
    }
    return v;
}

static ctl_status_t net_params_finite(const ctl_net_params_t *np, char net, unsigned order,
                                      ctl_where_t *w)
{
    const unsigned h = np->n_neurons;
    if (!ctl_is_finite(np->delta)) {
        return found(w, CTL_ERR_NONFINITE, net, "delta", -1, -1);
    }
    for (unsigned i = 0U; i < h; i++) {
        const int jc = first_nonfinite(np->centre[i], order);
        const int js = first_nonfinite(np->sigma[i], order);
        if (jc >= 0) {
            return found(w, CTL_ERR_NONFINITE, net, "centres", (int)i, jc);
        }
        if (js >= 0) {
            return found(w, CTL_ERR_NONFINITE, net, "sigma", (int)i, js);
        }
    }
    for (unsigned k = 0U; k < 4U; k++) {
        const int at = first_nonfinite(net_vector(np, k), h + 1U);
        if (at >= 0) {
            return found(w, CTL_ERR_NONFINITE, net, net_vector_names[k], at, -1);
        }
    }
    return CTL_OK;
}

#define CTL_N_SCALARS 13U

static ctl_status_t scalars_finite(const ctl_params_t *p, ctl_where_t *w)
{
    const float v[CTL_N_SCALARS] = {p->ts_s, p->lambda, p->k_s, p->phi,  p->s_lim,      p->g_m,
                       p->d,    p->d_f,    p->d_g, p->u_max, p->slew_per_s, p->u_safe,
                       p->u_min};
    static const char *const names[CTL_N_SCALARS] = {"ts_s", "lambda", "k_s", "phi", "s_lim", "g_m", "d",
                                        "d_f", "d_g", "actuator.u_max", "actuator.slew_per_s",
                                        "u_safe", "actuator.u_min"};
    const int at = first_nonfinite(v, CTL_N_SCALARS);
    return (at < 0) ? CTL_OK : found(w, CTL_ERR_NONFINITE, 0, names[at], -1, -1);
}

static ctl_status_t validate_widths(const ctl_net_params_t *np, char net, unsigned order,
                                    ctl_where_t *w)
{
    for (unsigned i = 0U; i < (unsigned)np->n_neurons; i++) {
        for (unsigned j = 0U; j < order; j++) {
            const float s = np->sigma[i][j];
            if (!(s > 0.0f) || !ctl_is_finite(1.0f / s)) {
                return found(w, CTL_ERR_WIDTH, net, "sigma", (int)i, (int)j);
            }
        }
    }
    return CTL_OK;
}

static ctl_status_t validate_box(const ctl_net_params_t *np, char net, ctl_where_t *w)
{
    const unsigned size = (unsigned)np->n_neurons + 1U;
    for (unsigned i = 0U; i < size; i++) {
        if (!(np->lower[i] <= np->upper[i])) {
            return found(w, CTL_ERR_BOX, net, "lower", (int)i, -1);
        }
        if (!(np->theta0[i] >= np->lower[i]) || !(np->theta0[i] <= np->upper[i])) {
            return found(w, CTL_ERR_BOX, net, "theta0", (int)i, -1);
        }
    }
    if (!(np->delta > 0.0f)) {
        return found(w, CTL_ERR_DELTA, net, "delta", -1, -1);
    }
    for (unsigned i = 0U; i < size; i++) {
        if (!(np->gamma[i] > 0.0f)) {
            return found(w, CTL_ERR_GAMMA, net, "gamma", (int)i, -1);
        }
    }
    /* Omega_delta = [a - delta, b + delta] must be representable: the clamp uses its ends */
    for (unsigned i = 0U; i < size; i++) {
        if (!ctl_is_finite(np->lower[i] - np->delta)) {
            return found(w, CTL_ERR_OMEGA_OVERFLOW, net, "lower", (int)i, -1);
        }
        if (!ctl_is_finite(np->upper[i] + np->delta)) {
            return found(w, CTL_ERR_OMEGA_OVERFLOW, net, "upper", (int)i, -1);
        }
    }
    return CTL_OK;
}

/* (A7) with the discrete-time band: every g parameter keeps one sign over Omega_delta */
static ctl_status_t validate_g_sign(const ctl_net_params_t *np, ctl_where_t *w)
{
    const unsigned size = (unsigned)np->n_neurons + 1U;
    for (unsigned i = 0U; i < size; i++) {
        const bool positive = (np->lower[i] - np->delta) > 0.0f;
        const bool negative = (np->upper[i] + np->delta) < 0.0f;
        if (!positive && !negative) {
            return found(w, CTL_ERR_G_BOX_ZERO, 'g', "lower", (int)i, -1);
        }
    }
    return CTL_OK;
}

static ctl_status_t validate_scalars(const ctl_params_t *p, ctl_where_t *w)
{
    ctl_status_t st = CTL_OK;
    if ((p->order < 1U) || (p->order > (uint8_t)CTL_MAX_ORDER)) {
        st = found(w, CTL_ERR_ORDER, 0, "order", -1, -1);
    } else if (scalars_finite(p, w) != CTL_OK) {
        st = CTL_ERR_NONFINITE;
    } else if (!(p->ts_s >= CTL_TS_MIN_S) || !(p->ts_s <= CTL_TS_MAX_S)) {
        st = found(w, CTL_ERR_PERIOD, 0, "ts_s", -1, -1);
    } else if (!(p->lambda >= 0.0f)) {
        st = found(w, CTL_ERR_GAIN, 0, "lambda", -1, -1);
    } else if (!(p->k_s > 0.0f)) {
        st = found(w, CTL_ERR_GAIN, 0, "k_s", -1, -1);
    } else if (!(p->phi > 0.0f)) {
        st = found(w, CTL_ERR_PHI, 0, "phi", -1, -1);
    } else if (!(p->s_lim > p->phi)) {
        st = found(w, CTL_ERR_S_LIM, 0, "s_lim", -1, -1);
    } else if (!(p->g_m > 0.0f)) {
        st = found(w, CTL_ERR_G_MIN, 0, "g_m", -1, -1);
    } else if (!(p->d >= 0.0f)) {
        st = found(w, CTL_ERR_BOUND, 0, "d", -1, -1);
    } else if (!(p->d_f >= 0.0f)) {
        st = found(w, CTL_ERR_BOUND, 0, "d_f", -1, -1);
    } else if (!(p->d_g >= 0.0f)) {
        st = found(w, CTL_ERR_BOUND, 0, "d_g", -1, -1);
    } else {
        /* scalars fine */
    }
    return st;
}

/* Whether the slew step moves a command of the largest magnitude the range allows: u + step
 * must differ from u in single precision at |u| = max(|u_min|, |u_max|), where the spacing
 * of floats is widest, or the slew limit would hold the command there for ever. */
static bool slew_step_moves(const ctl_params_t *p)
{
    const float u = (fabsf(p->u_min) > fabsf(p->u_max)) ? fabsf(p->u_min) : fabsf(p->u_max);
    const float moved = u + (p->slew_per_s * p->ts_s); /* rounded to float (C99 6.3.1.8) */
    return moved > u;
}

static ctl_status_t validate_actuator(const ctl_params_t *p, ctl_where_t *w)
{
    ctl_status_t st = CTL_OK;
    const bool mode_known = (p->switching_mode == CTL_SWITCHING_DISCRETE) ||
                            (p->switching_mode == CTL_SWITCHING_PAPER);
    if (!mode_known) {
        return found(w, CTL_ERR_SWITCH_MODE, 0, "switching_mode", -1, -1);
    }
    const bool known = (p->antiwindup == CTL_ANTIWINDUP_FREEZE) ||
                       (p->antiwindup == CTL_ANTIWINDUP_NONE) ||
                       (p->antiwindup == CTL_ANTIWINDUP_UC);
    if (!(p->u_max > 0.0f)) {
        st = found(w, CTL_ERR_ACTUATOR, 0, "actuator.u_max", -1, -1);
    } else if (!((fabsf(p->input_sign) >= 1.0f) && (fabsf(p->input_sign) <= 1.0f))) {
        st = found(w, CTL_ERR_INPUT_SIGN, 0, "actuator.input_sign", -1, -1);
    } else if (!(p->u_min < p->u_max)) {
        st = found(w, CTL_ERR_ACTUATOR_RANGE, 0, "actuator.u_min", -1, -1);
    } else if (!(p->slew_per_s > 0.0f)) {
        st = found(w, CTL_ERR_ACTUATOR, 0, "actuator.slew_per_s", -1, -1);
    } else if (!known) {
        st = found(w, CTL_ERR_ACTUATOR, 0, "actuator.antiwindup", -1, -1);
    } else if (!(p->slew_per_s * p->ts_s >= FLT_MIN) || !ctl_is_finite(p->slew_per_s * p->ts_s)) {
        st = found(w, CTL_ERR_SLEW_STEP, 0, "actuator.slew_per_s", -1, -1);
    } else if (!slew_step_moves(p)) {
        st = found(w, CTL_ERR_SLEW_RESOLUTION, 0, "actuator.slew_per_s", -1, -1);
    } else if ((p->u_safe < p->u_min) || (p->u_safe > p->u_max)) {
        st = found(w, CTL_ERR_SAFE_OUTPUT, 0, "u_safe", -1, -1);
    } else {
        /* actuator fine */
    }
    return st;
}

/* ---- the law's bounds ---------------------------------------------------------------------
 * A set that validates steps without CTL_REJECT_NUMERIC at rest, and wherever |S| <= S_LIM,
 * k^T e = 0 and y_d^(n) = 0, for any state and any estimates within Omega_delta (ctl.h).
 * Every regressor entry is in [0, 1] (Gaussians and the bias), so |theta^T xi| <= sum_i
 * max |theta_i| over Omega_delta, and every term of the denominator, max(theta_gi xi_gi,
 * g_m), is in [g_m, max(b_gi + delta, g_m)]. Rounding is monotone, so a bound computed in
 * float, in the step's order of operations, that is finite bounds what the step computes
 * (to a rounding at the very end of the range). Written without calls (no fmaxf, no
 * ctl_is_finite): ctl_validate_at() runs in the control tick for an XCP retune, and so its
 * frame stays small. */

static bool bounded(float v) /* finite: false for NaN and for +-Inf */
{
    return fabsf(v) <= FLT_MAX;
}

static float larger(float a, float b)
{
    return (a > b) ? a : b;
}

/* The ends of entry i of a network's Omega_delta, [a_i - delta, b_i + delta], by magnitude:
 * *near the one nearest zero, the result the other. */
static float omega_far(const ctl_net_params_t *np, unsigned i, float *near)
{
    const float lo = fabsf(np->lower[i] - np->delta);
    const float hi = fabsf(np->upper[i] + np->delta);
    *near = (lo < hi) ? lo : hi;
    return larger(lo, hi);
}

/* sum_i max(|a_i - delta|, |b_i + delta|): the largest |theta^T xi| over Omega_delta. *at is
 * the entry of the largest term (the bound to name). */
static float omega_abs_sum(const ctl_net_params_t *np, int *at)
{
    float sum = 0.0f;
    float largest = -1.0f;
    for (unsigned i = 0U; i <= (unsigned)np->n_neurons; i++) {
        float near = 0.0f;
        const float m = omega_far(np, i, &near);
        sum += m;
        if (m > largest) {
            largest = m;
            *at = (int)i;
        }
    }
    return sum;
}

/* Which end of entry i is the larger in magnitude: "lower" or "upper". */
static const char *far_end(const ctl_net_params_t *np, unsigned i)
{
    return (fabsf(np->lower[i] - np->delta) > fabsf(np->upper[i] + np->delta)) ? "lower"
                                                                                : "upper";
}

/* The correction (20)-(21) divides by theta_gi: |C_i| and |xi_gi + C_i| are at most
 * g_m / min |theta_gi| + 1 over Omega_delta (a corrected term has xi_gi + C_i = g_m /
 * theta_gi), which excludes zero (validate_g_sign). */
static float correction_bound(const ctl_params_t *p, unsigned i)
{
    float near = 0.0f;
    (void)omega_far(&p->g, i, &near);
    return (p->g_m / near) + 1.0f;
}

/* The denominator of (18) and the correction (20)-(21), entry by entry. C_i's numerator
 * g_m - theta_gi xi_gi is at most g_m for a positive entry (corrected only when theta_gi
 * xi_gi <= g_m), g_m + |a_gi - delta| for a negative one. */
static ctl_status_t den_bounds(const ctl_params_t *p, ctl_where_t *w)
{
    float den_max = 0.0f;
    for (unsigned i = 0U; i <= (unsigned)p->g.n_neurons; i++) {
        const float lo = p->g.lower[i] - p->g.delta;
        den_max += larger(p->g.upper[i] + p->g.delta, p->g_m);
        if (!bounded(den_max)) {
            return found(w, CTL_ERR_DEN_OVERFLOW, 'g', "upper", (int)i, -1);
        }
        if (!bounded(correction_bound(p, i))) { /* named: the end nearest zero */
            return found(w, CTL_ERR_DEN_OVERFLOW, 'g', (lo > 0.0f) ? "lower" : "upper",
                         (int)i, -1);
        }
        if ((lo < 0.0f) && !bounded(p->g_m - lo)) {
            return found(w, CTL_ERR_DEN_OVERFLOW, 'g', "lower", (int)i, -1);
        }
    }
    return CTL_OK;
}

/* The largest |u_c| in the region, (max |f_hat| + K_S S_LIM + D) / g_m (the denominator is
 * >= g_m), into *uc_max; CTL_ERR_UC_OVERFLOW naming the largest of the three. */
static ctl_status_t uc_bound(const ctl_params_t *p, float f_max, int f_at, float *uc_max,
                             ctl_where_t *w)
{
    const float ks_s = p->k_s * p->s_lim;
    *uc_max = (f_max + ks_s + p->d) / p->g_m;
    if (bounded(*uc_max)) {
        return CTL_OK;
    }
    if (!bounded(ks_s) || ((ks_s >= f_max) && (ks_s >= p->d))) {
        return found(w, CTL_ERR_UC_OVERFLOW, 0, "k_s", -1, -1);
    }
    if (p->d >= f_max) {
        return found(w, CTL_ERR_UC_OVERFLOW, 0, "d", -1, -1);
    }
    return found(w, CTL_ERR_UC_OVERFLOW, 'f', far_end(&p->f, (unsigned)f_at), f_at, -1);
}

/* The rates of (17), when it runs: |S_Delta| <= S_LIM - Phi, xi_f in [0, 1], |xi_g + C| as
 * correction_bound(). */
static ctl_status_t rate_bounds(const ctl_params_t *p, float uc_max, ctl_where_t *w)
{
    const float band = p->s_lim - p->phi;
    for (unsigned i = 0U; p->adapt && (i <= (unsigned)p->f.n_neurons); i++) {
        if (!bounded(p->f.gamma[i] * band)) {
            return found(w, CTL_ERR_RATE_OVERFLOW, 'f', "gamma", (int)i, -1);
        }
    }
    for (unsigned i = 0U; p->adapt && (i <= (unsigned)p->g.n_neurons); i++) {
        if (!bounded(((p->g.gamma[i] * band) * correction_bound(p, i)) * uc_max)) {
            return found(w, CTL_ERR_RATE_OVERFLOW, 'g', "gamma", (int)i, -1);
        }
    }
    return CTL_OK;
}

static ctl_status_t validate_law_bounds(const ctl_params_t *p, float sum_mf, float sum_mg,
                                        ctl_where_t *w)
{
    int f_at = 0;
    float uc_max = 0.0f;
    /* (A1) with (A4): some estimate in the g box must reach g_m, |theta_g^T xi_g| <= sum M_gi */
    if (p->g_m > sum_mg) {
        return found(w, CTL_ERR_G_MIN_BOX, 0, "g_m", -1, -1);
    }
    const float f_max = omega_abs_sum(&p->f, &f_at);
    if (!bounded(f_max)) {
        return found(w, CTL_ERR_F_HAT_OVERFLOW, 'f', far_end(&p->f, (unsigned)f_at), f_at, -1);
    }
    ctl_status_t st = den_bounds(p, w);
    if (st == CTL_OK) {
        st = uc_bound(p, f_max, f_at, &uc_max, w);
    }
    if (st == CTL_OK) {
        /* u_sw (19) at the largest |u_c| (the discrete action is bounded by it; the paper's
         * relay applies it from |S| > S_LIM on), and u_c + u_sw */
        const float sw_g = ((p->d_g * sum_mg) * uc_max) / p->g_m;
        const float sw = (p->d_f * sum_mf + (p->d_g * sum_mg) * uc_max) / p->g_m;
        if (!bounded(sw) || !bounded(uc_max + sw)) {
            st = found(w, CTL_ERR_SWITCH_OVERFLOW, 0, bounded(sw_g) ? "d_f" : "d_g", -1, -1);
        }
    }
    if (st == CTL_OK) {
        st = rate_bounds(p, uc_max, w);
    }
    return st;
}

/* What the step derives once from the parameters must be finite: the coefficients
 * binom(n-1, i) lambda^i of S and k^T e, and the gains of the switching term (19). */
static ctl_status_t validate_derived(const ctl_params_t *p, ctl_where_t *w)
{
    metric_coeffs_t m;
    metric_coeffs_init(&m, p->order, p->lambda);
    if (!ctl_all_finite(m.coeff, p->order) || !ctl_is_finite(m.coeff[p->order - 1U] * p->lambda)) {
        return found(w, CTL_ERR_LAMBDA_OVERFLOW, 0, "lambda", -1, -1);
    }
    const float sum_mf = parameter_bound_sum(p->f.lower, p->f.upper, (unsigned)p->f.n_neurons + 1U);
    const float sum_mg = parameter_bound_sum(p->g.lower, p->g.upper, (unsigned)p->g.n_neurons + 1U);
    const bool f_ok = ctl_is_finite(sum_mf) && ctl_is_finite((p->d_f * sum_mf) / p->g_m);
    const bool g_ok = ctl_is_finite(sum_mg) && ctl_is_finite((p->d_g * sum_mg) / p->g_m);
    if (!f_ok) {
        return found(w, CTL_ERR_SWITCH_OVERFLOW, 0, "d_f", -1, -1);
    }
    if (!g_ok) {
        return found(w, CTL_ERR_SWITCH_OVERFLOW, 0, "d_g", -1, -1);
    }
    return validate_law_bounds(p, sum_mf, sum_mg, w);
}

ctl_status_t ctl_validate_at(const ctl_params_t *p, ctl_where_t *where)
{
    ctl_status_t st = CTL_OK;
    (void)found(where, CTL_OK, 0, "", -1, -1);
    if (p == NULL) {
        return CTL_ERR_NULL;
    }
    st = validate_scalars(p, where);
    if ((st == CTL_OK) && (p->f.n_neurons > (uint8_t)CTL_MAX_NEURONS)) {
        st = found(where, CTL_ERR_NEURONS, 'f', "centres", -1, -1);
    }
    if ((st == CTL_OK) && (p->g.n_neurons > (uint8_t)CTL_MAX_NEURONS)) {
        st = found(where, CTL_ERR_NEURONS, 'g', "centres", -1, -1);
    }
    if (st == CTL_OK) {
        st = net_params_finite(&p->f, 'f', p->order, where);
    }
    if (st == CTL_OK) {
        st = net_params_finite(&p->g, 'g', p->order, where);
    }
    if (st == CTL_OK) {
        st = validate_widths(&p->f, 'f', p->order, where);
    }
    if (st == CTL_OK) {
        st = validate_widths(&p->g, 'g', p->order, where);
    }
    if (st == CTL_OK) {
        st = validate_box(&p->f, 'f', where);
    }
    if (st == CTL_OK) {
        st = validate_box(&p->g, 'g', where);
    }
    if (st == CTL_OK) {
        st = validate_g_sign(&p->g, where);
    }
    if (st == CTL_OK) {
        st = validate_actuator(p, where);
    }
    if (st == CTL_OK) {
        st = validate_derived(p, where);
    }
    return st;
}

ctl_status_t ctl_validate(const ctl_params_t *p)
{
    return ctl_validate_at(p, NULL);
}

/* ---- the status codes' text ------------------------------------------------------------- */

const char *ctl_status_str(ctl_status_t status)
{
    const char *s = "unknown status";
    switch (status) {
    case CTL_OK: s = "ok"; break;
    case CTL_ERR_NULL: s = "NULL argument"; break;
    case CTL_ERR_NONFINITE: s = "a parameter is NaN or infinite"; break;
    case CTL_ERR_ORDER: s = "order outside 1..CTL_MAX_ORDER"; break;
    case CTL_ERR_PERIOD: s = "period ts_s must be in [1e-6, 3600] s"; break;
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
    case CTL_ERR_SAFE_OUTPUT: s = "u_safe must be in [u_min, u_max]"; break;
    case CTL_ERR_ACTUATOR_RANGE: s = "actuator u_min must be < u_max"; break;
    case CTL_ERR_INPUT_SIGN: s = "actuator input_sign must be 1 or -1"; break;
    case CTL_ERR_OMEGA_OVERFLOW: s = "a box widened by delta overflows single precision"; break;
    case CTL_ERR_SWITCH_OVERFLOW:
        s = "the switching gain (19), D_f sum M_f / g_m or D_g sum M_g / g_m, or u_c + u_sw at "
            "the largest |u_c|, overflows";
        break;
    case CTL_ERR_LAMBDA_OVERFLOW: s = "lambda^(n-1) overflows single precision"; break;
    case CTL_ERR_REFERENCE:
        s = "the reference is not finite, or it or a derivative up to y_d^(n) overflows";
        break;
    case CTL_ERR_SWITCH_MODE: s = "switching_mode must be \"discrete\" or \"paper\""; break;
    case CTL_ERR_APP_CONFIG: s = "app.stale_periods and app.telemetry_divider must be >= 1"; break;
    case CTL_ERR_SLEW_STEP: s = "slew_per_s * ts_s, the step per period, is 0 or overflows"; break;
    case CTL_ERR_G_MIN_BOX:
        s = "g_m is above the g box: |theta_g^T xi_g| <= sum_i max(|lower_i|, |upper_i|) < g_m";
        break;
    case CTL_ERR_F_HAT_OVERFLOW:
        s = "the largest |f_hat|, sum_i max(|lower_i - delta|, |upper_i + delta|), overflows";
        break;
    case CTL_ERR_DEN_OVERFLOW:
        s = "the g box gives a denominator of (18), or a correction C of (20)-(21), "
            "g_m / min |theta_g| over Omega_delta, that overflows";
        break;
    case CTL_ERR_UC_OVERFLOW:
        s = "the largest |u_c| within |S| <= s_lim, (max |f_hat| + k_s s_lim + d) / g_m, "
            "overflows";
        break;
    case CTL_ERR_RATE_OVERFLOW:
        s = "an adaptation rate (17) within |S| <= s_lim overflows: gamma (s_lim - phi) "
            "|xi + C| |u_c|";
        break;
    case CTL_ERR_SLEW_RESOLUTION:
        s = "slew_per_s * ts_s, the step per period, is below the float spacing at "
            "max(|u_min|, |u_max|): the command could never move";
        break;
    case CTL_REJECT_NONFINITE: s = "input rejected: NaN or Inf in x or yd"; break;
    case CTL_REJECT_TIME: s = "input rejected: time not after the previous sample"; break;
    case CTL_REJECT_NUMERIC: s = "step rejected: law overflowed"; break;
    default: break;
    }
    return s;
}
