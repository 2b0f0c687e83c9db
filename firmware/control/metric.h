/**
 * @file metric.h
 * @brief Tracking error, the tracking error metric S and its boundary layer S_Delta.
 *
 * Paper section 2: e = y - y_d, S = (d/dt + lambda)^(n-1) e, S' = e^(n) + k^T e.
 * With the state in phase-variable form, e^(i) = x_(i+1) - y_d^(i) for i = 0..n-1.
 * All functions are pure, reentrant and safe to call from an interrupt.
 */
#ifndef METRIC_H
#define METRIC_H

#include <stdint.h>

#include "ctl_config.h"

/** Coefficients of S for one plant order: coeff[i] = C(n-1, i) * lambda^i, i = 0..n-1. */
typedef struct {
    uint8_t order;                 /**< plant order n, 1..CTL_MAX_ORDER */
    float coeff[CTL_MAX_ORDER];    /**< coeff[0] = 1 */
} metric_coeffs_t;

/**
 * Fill the coefficients of S = sum_i C(n-1, i) lambda^i e^(n-1-i).
 * @param order   plant order n, 1..CTL_MAX_ORDER (caller validated)
 * @param lambda  pole of the error filter, >= 0, in 1/s
 */
void metric_coeffs_init(metric_coeffs_t *m, uint8_t order, float lambda);

/**
 * Tracking errors e^(i) = x[i] - yd[i], i = 0..n-1.
 * @param x   plant state (x1..xn), SI units of y and its derivatives
 * @param yd  reference y_d and its derivatives; only yd[0..n-1] are read
 * @param e   out: e[i] = e^(i)
 */
void tracking_errors(const metric_coeffs_t *m, const float x[], const float yd[], float e[]);

/** S = sum_{i=0}^{n-1} C(n-1, i) lambda^i e^(n-1-i). */
float tracking_metric(const metric_coeffs_t *m, const float e[]);

/** k^T e = sum_{i=1}^{n-1} C(n-1, i) lambda^i e^(n-i), so that S' = e^(n) + k^T e (6). */
float metric_kte(const metric_coeffs_t *m, const float e[]);

/**
 * Boundary-layer metric S_Delta = S - Phi sat(S/Phi): exactly zero for |S| <= Phi (8), and
 * S - Phi or S + Phi outside (no rounding of a product and a quotient in between).
 * Uses the corrected form of the paper's misprint (see docs/errata.md).
 * @param phi boundary layer width, > 0
 */
float boundary_layer_metric(float s, float phi);

#endif /* METRIC_H */
