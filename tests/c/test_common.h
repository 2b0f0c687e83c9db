/**
 * @file test_common.h
 * @brief Shared fixture for the cmocka unit tests: cmocka includes, a float-near assertion
 *        and a valid parameter set (the paper's controller, order 2, 8 + 1 f weights).
 */
#ifndef TEST_COMMON_H
#define TEST_COMMON_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "ctl.h"

/** |a - b| <= tol, with a message showing both values. */
#define assert_near(a, b, tol)                                                                   \
    do {                                                                                         \
        const double a_ = (double)(a);                                                           \
        const double b_ = (double)(b);                                                           \
        if (!(fabs(a_ - b_) <= (double)(tol))) {                                                 \
            fail_msg("%s = %.9g, expected %.9g (tol %.3g)", #a, a_, b_, (double)(tol));          \
        }                                                                                        \
    } while (0)

/** Deterministic pseudo-random numbers for the long random tests (xorshift32). */
static inline float test_rand_uniform(uint32_t *state, float lo, float hi)
{
    uint32_t x = *state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *state = x;
    return lo + (hi - lo) * ((float)(x >> 8) / 16777216.0f);
}

/** A valid configuration close to the paper's (order 2, f: 8 neurons + bias, g: bias only). */
static inline void test_params_paper(ctl_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->order = 2U;
    p->ts_s = 0.001f;
    p->lambda = 10.0f;
    p->k_s = 20.0f;
    p->phi = 0.01f;
    p->s_lim = 0.1f;
    p->g_m = 0.05f;
    p->d = 0.01f;
    p->d_f = 0.01f;
    p->d_g = 1e-4f;
    p->adapt = true;
    p->switching = true;
    p->input_sign = 1.0f;
    p->u_min = -10.0f;
    p->u_max = 10.0f;
    p->slew_per_s = 20000.0f;
    p->antiwindup = CTL_ANTIWINDUP_FREEZE;
    p->u_safe = 0.0f;
    p->f.n_neurons = 8U;
    for (unsigned i = 0U; i < 8U; i++) {
        p->f.centre[i][0] = -0.5625f + 0.375f * (float)(i / 2U);
        p->f.centre[i][1] = (i % 2U == 0U) ? -0.375f : 0.375f;
        p->f.sigma[i][0] = 0.5625f;
        p->f.sigma[i][1] = 1.125f;
    }
    for (unsigned i = 0U; i < 9U; i++) {
        p->f.theta0[i] = 0.1f * (float)i - 0.4f;
        p->f.lower[i] = -60.0f;
        p->f.upper[i] = 60.0f;
        p->f.gamma[i] = 2000.0f;
    }
    p->f.delta = 5.0f;
    p->g.n_neurons = 0U;
    p->g.theta0[0] = 1.0f;
    p->g.lower[0] = 0.6f;
    p->g.upper[0] = 13.75f;
    p->g.gamma[0] = 2000.0f;
    p->g.delta = 0.3f;
}

#endif /* TEST_COMMON_H */
