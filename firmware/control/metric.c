/** @file metric.c @brief Tracking error metric, see metric.h. */
#include "metric.h"

#include "ctl_math.h"

void metric_coeffs_init(metric_coeffs_t *m, uint8_t order, float lambda)
{
    CTL_ASSERT((order >= 1U) && (order <= CTL_MAX_ORDER));
    float lambda_pow = 1.0f;
    m->order = order;
    for (unsigned i = 0U; i < (unsigned)CTL_MAX_ORDER; i++) {
        m->coeff[i] = 0.0f;
    }
    for (unsigned i = 0U; i < (unsigned)order; i++) {
        m->coeff[i] = ctl_binomial((unsigned)order - 1U, i) * lambda_pow;
        lambda_pow *= lambda;
    }
}

void tracking_errors(const metric_coeffs_t *m, const float x[], const float yd[], float e[])
{
    for (unsigned i = 0U; i < (unsigned)m->order; i++) {
        e[i] = x[i] - yd[i];
    }
}

/* S = (d/dt + lambda)^(n-1) e, section 2 */
float tracking_metric(const metric_coeffs_t *m, const float e[])
{
    const unsigned n = m->order;
    float s = 0.0f;
    for (unsigned i = 0U; i < n; i++) {
        s += m->coeff[i] * e[n - 1U - i];
    }
    return s;
}

/* k^T e of (6) */
float metric_kte(const metric_coeffs_t *m, const float e[])
{
    const unsigned n = m->order;
    float kte = 0.0f;
    for (unsigned i = 1U; i < n; i++) {
        kte += m->coeff[i] * e[n - i];
    }
    return kte;
}

/* S_Delta = S - Phi sat(S/Phi), (8) with the erratum applied: exactly 0 inside the layer,
 * S -+ Phi outside. Written by cases: computed as s - phi * (s / phi), rounding left +-5e-10
 * inside the layer, and the estimates moved by that noise where (8) says they must not. */
float boundary_layer_metric(float s, float phi)
{
    float sd = 0.0f;
    if (s > phi) {
        sd = s - phi;
    } else if (s < -phi) {
        sd = s + phi;
    } else {
        /* |S| <= Phi (or NaN, which the step rejects before it gets here) */
    }
    return sd;
}
