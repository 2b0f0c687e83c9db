/** @file reference.c @brief Sum-of-sines reference, see reference.h. */
#include "reference.h"

#include <math.h>

#include "ctl_math.h"

#define HALF_PI_F 1.57079632679489662f

/* (uint32_t)(t_us / 1000000) and t_us % 1000000 by long division a byte at a time in 32 bits:
 * the same numbers, without the 64-bit division (on the Cortex-M4 it links 700 B of
 * __udivmoddi4). The remainder stays below 10^6 < 2^20, so (r << 8) | byte fits. */
static void split_seconds(uint64_t t_us, uint32_t *s, uint32_t *us)
{
    uint32_t q = 0U;
    uint32_t r = 0U;
    for (unsigned i = 0U; i < 8U; i++) {
        const uint32_t d = (r << 8) | (uint32_t)((t_us >> (56U - (8U * i))) & 0xFFU);
        q = (q << 8) | (d / 1000000U);
        r = d % 1000000U;
    }
    *s = q;
    *us = r;
}

void reference_derivatives(const reference_t *r, uint64_t t_us, unsigned order, float yd[])
{
    /* 32-bit conversions are single instructions on the FPU (whole seconds fit for 136 years) */
    uint32_t whole_s = 0U;
    uint32_t rest_us = 0U;
    split_seconds(t_us, &whole_s, &rest_us);
    const float t = (float)whole_s + (float)rest_us * 1e-6f;
    for (unsigned k = 0U; k <= order; k++) {
        yd[k] = (k == 0U) ? r->offset : 0.0f;
    }
    for (unsigned j = 0U; j < (unsigned)r->n_sines; j++) {
        const float w = r->omega_rad_s[j];
        const float phase = w * t + r->phase_rad[j];
        float wk = 1.0f;
        for (unsigned k = 0U; k <= order; k++) {
            yd[k] += r->amplitude[j] * wk * sinf(phase + (float)k * HALF_PI_F);
            wk *= w;
        }
    }
}

int reference_valid(const reference_t *r, unsigned order)
{
    int ok = (r->n_sines <= REF_MAX_SINES) && ctl_is_finite(r->offset) &&
             (order <= (unsigned)CTL_MAX_ORDER);
    for (unsigned j = 0U; ok && (j < (unsigned)r->n_sines); j++) {
        ok = ctl_is_finite(r->amplitude[j]) && ctl_is_finite(r->omega_rad_s[j]) &&
             ctl_is_finite(r->phase_rad[j]);
    }
    /* the bound |offset| + sum_j |A_j| |w_j|^k on |y_d^(k)| must be finite for k = 0..order */
    for (unsigned k = 0U; ok && (k <= order); k++) {
        float bound = (k == 0U) ? fabsf(r->offset) : 0.0f;
        for (unsigned j = 0U; j < (unsigned)r->n_sines; j++) {
            float term = fabsf(r->amplitude[j]);
            for (unsigned i = 0U; i < k; i++) {
                term *= fabsf(r->omega_rad_s[j]);
            }
            bound += term;
        }
        ok = ctl_is_finite(bound);
    }
    return ok;
}
