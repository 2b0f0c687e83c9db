/**
 * @file reference.h
 * @brief Reference trajectory generator: y_d(t) = offset + sum_j A_j sin(w_j t + p_j) with its
 *        derivatives y_d^(0..n), in single precision.
 *
 * Time comes in as microseconds and is split into whole seconds and the fraction before the
 * conversion to float, so the phase resolution is w * ulp(t): 2 microradians at t = 20 s and
 * w = 1 rad/s, 1 milliradian after about 2.3 hours.
 * Pure and reentrant; safe to call from an interrupt.
 */
#ifndef REFERENCE_H
#define REFERENCE_H

#include <stdint.h>

#include "ctl_config.h"

/** Largest number of sine components. */
#define REF_MAX_SINES 4

/** A sum of sines. Components past n_sines are ignored. */
typedef struct {
    uint8_t n_sines;                 /**< 0..REF_MAX_SINES (0: constant offset) */
    float amplitude[REF_MAX_SINES];  /**< A_j, units of y */
    float omega_rad_s[REF_MAX_SINES]; /**< w_j, rad/s */
    float phase_rad[REF_MAX_SINES];  /**< p_j, rad */
    float offset;                    /**< units of y */
} reference_t;

/**
 * y_d and its derivatives at t_us.
 * @param order  plant order n, 1..CTL_MAX_ORDER
 * @param yd     out: order + 1 values, yd[k] = y_d^(k)
 */
void reference_derivatives(const reference_t *r, uint64_t t_us, unsigned order, float yd[]);

/**
 * True when n_sines <= REF_MAX_SINES, every field is finite, and so is the bound
 * |offset| + sum_j |A_j| |w_j|^k of each derivative k = 0..order (so no y_d^(k) overflows).
 * @param order  plant order n, 0..CTL_MAX_ORDER
 */
int reference_valid(const reference_t *r, unsigned order);

#endif /* REFERENCE_H */
