/** @file reentry.c @brief Bumpless re-entry after a gap, see reentry.h. */
#include "reentry.h"

#include <math.h>

#define REENTRY_SPAN 40.0f /* the blend lasts 40 / b: exp(-40) ~ 4e-18 */

/* d/dtau of exp(-b tau) p(tau) is exp(-b tau) (p' - b p): p's coefficients, in place */
static void derivative(float q[], unsigned n, float b)
{
    for (unsigned j = 0U; j < n; j++) {
        const float next = ((j + 1U) < n) ? (float)(j + 1U) * q[j + 1U] : 0.0f;
        q[j] = next - (b * q[j]);
    }
}

/* D^(k)(0) for the coefficients c */
static float derivative_at_zero(const float c[], unsigned n, unsigned k, float b)
{
    float q[CTL_MAX_ORDER];
    for (unsigned j = 0U; j < n; j++) {
        q[j] = c[j];
    }
    for (unsigned d = 0U; d < k; d++) {
        derivative(q, n, b);
    }
    return q[0];
}

void reentry_start(reentry_t *r, unsigned n, float lambda, uint64_t t0_us, const float e[])
{
    /* D^(k)(0) = k! c_k + (terms in c_0..c_{k-1}): solved in order */
    r->rate = (lambda > 0.0f) ? lambda : 1.0f;
    float factorial = 1.0f;
    for (unsigned k = 0U; k < n; k++) {
        r->c[k] = 0.0f;
    }
    for (unsigned k = 0U; k < n; k++) {
        factorial *= (k > 0U) ? (float)k : 1.0f;
        r->c[k] = (e[k] - derivative_at_zero(r->c, n, k, r->rate)) / factorial;
    }
    r->t0_us = t0_us;
    r->active = true;
}

void reentry_apply(reentry_t *r, uint64_t t_us, unsigned n, float yd[])
{
    const float span_us = (REENTRY_SPAN / r->rate) * 1.0e6f;
    const uint64_t dt_us = t_us - r->t0_us; /* 32-bit from here: no 64-bit float helpers */
    if (r->active && ((t_us < r->t0_us) || (dt_us > (uint64_t)UINT32_MAX) ||
                      ((float)(uint32_t)dt_us > span_us))) {
        r->active = false;
    }
    if (r->active) {
        const float tau = (float)(uint32_t)dt_us * 1.0e-6f;
        const float decay = expf(-r->rate * tau);
        float q[CTL_MAX_ORDER];
        for (unsigned j = 0U; j < n; j++) {
            q[j] = r->c[j];
        }
        for (unsigned k = 0U; k <= n; k++) {
            float p = 0.0f;
            for (unsigned j = n; j > 0U; j--) {
                p = (p * tau) + q[j - 1U]; /* Horner */
            }
            yd[k] += decay * p;
            derivative(q, n, r->rate);
        }
    }
}
