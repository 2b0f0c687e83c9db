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

static ctl_status_t net_params_finite(const ctl_net_params_t *np, char net, unsigned order,
                                      ctl_where_t *w)
{
    const unsigned h = np->n_neurons;
    const struct {
        const char *name;
        const float *v;
    } vec[] = {{"theta0", np->theta0}, {"lower", np->lower}, {"upper", np->upper},
               {"gamma", np->gamma}};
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
    for (unsigned k = 0U; k < sizeof vec / sizeof vec[0]; k++) {
        const int at = first_nonfinite(vec[k].v, h + 1U);
        if (at >= 0) {
            return found(w, CTL_ERR_NONFINITE, net, vec[k].name, at, -1);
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
    } else if ((p->u_safe < p->u_min) || (p->u_safe > p->u_max)) {
        st = found(w, CTL_ERR_SAFE_OUTPUT, 0, "u_safe", -1, -1);
    } else {
        /* actuator fine */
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
    return CTL_OK;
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
        s = "the switching gain (19), D_f sum M_f / g_m or D_g sum M_g / g_m, overflows";
        break;
    case CTL_ERR_LAMBDA_OVERFLOW: s = "lambda^(n-1) overflows single precision"; break;
    case CTL_ERR_REFERENCE:
        s = "the reference is not finite, or it or a derivative up to y_d^(n) overflows";
        break;
    case CTL_ERR_SWITCH_MODE: s = "switching_mode must be \"discrete\" or \"paper\""; break;
    case CTL_ERR_APP_CONFIG: s = "app.stale_periods and app.telemetry_divider must be >= 1"; break;
    case CTL_ERR_SLEW_STEP: s = "slew_per_s * ts_s, the step per period, is 0 or overflows"; break;
    case CTL_REJECT_NONFINITE: s = "input rejected: NaN or Inf in x or yd"; break;
    case CTL_REJECT_TIME: s = "input rejected: time not after the previous sample"; break;
    case CTL_REJECT_NUMERIC: s = "step rejected: law overflowed"; break;
    default: break;
    }
    return s;
}
