/**
 * @file reentry.h
 * @brief Bumpless re-entry: after a gap in the samples (the application's stale fault) the
 *        law restarts from where the plant is, not from the error the gap let grow.
 *
 * At the first sample after the gap the reference becomes y_d + D, with
 *
 *     D(tau) = exp(-b tau) p(tau),   p a polynomial of degree n - 1,   tau = t - t_0,
 *
 * whose value and first n - 1 derivatives at tau = 0 equal the tracking error
 * e_i = x_i - y_d^(i) of that sample. The law then sees e = 0 and S = 0 there, the plant is
 * asked to go on from its own state, and the blend decays at b = lambda, the sliding
 * surface's own rate (1/s; 1 when lambda = 0), so after about 40 / b it is gone and the
 * original reference is tracked again. The estimates are kept. Pure: no state but the
 * reentry_t; call from the control context.
 */
#ifndef REENTRY_H
#define REENTRY_H

#include <stdbool.h>
#include <stdint.h>

#include "ctl_config.h"

/** A re-entry blend in progress (active) or none. */
typedef struct {
    bool active;                /**< the blend is added to the reference */
    uint64_t t0_us;             /**< the plant time of the re-entry sample, us */
    float rate;                 /**< b, 1/s, > 0 */
    float c[CTL_MAX_ORDER];     /**< p(tau) = sum_j c[j] tau^j, tau in s */
} reentry_t;

/**
 * Start a blend at plant time t0_us from the errors e[0..n-1] = x_i - y_d^(i).
 * @param n      the plant's order, 1..CTL_MAX_ORDER
 * @param lambda the law's lambda, >= 0 (the rate b; 1 when 0)
 */
void reentry_start(reentry_t *r, unsigned n, float lambda, uint64_t t0_us, const float e[]);

/**
 * Add D^(0..n)(t_us - t0) to yd[0..n] while the blend lasts (40 / b); afterwards, or for a
 * time before t0 (a plant that restarted its clock), the blend ends and yd is unchanged.
 */
void reentry_apply(reentry_t *r, uint64_t t_us, unsigned n, float yd[]);

#endif /* REENTRY_H */
