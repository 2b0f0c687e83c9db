/**
 * @file rbf.h
 * @brief Gaussian RBF regressor of one network, eqs. (3)-(5).
 *
 * xi(x) = (R_1(x) ... R_H(x), 1)^T with
 * R_i(x) = exp(-sum_j ((x_j - c_ij) / sigma_ij)^2): eq. (3) with a per-axis width, which is
 * the paper's ||x - c_i|| / sigma_i when all sigma_ij of a neuron are equal.
 * H = 0 gives the bias-only regressor xi = (1), as the paper uses for g.
 * Pure and reentrant; safe to call from an interrupt.
 */
#ifndef RBF_H
#define RBF_H

#include <stdint.h>

#include "ctl_config.h"

/** One network's fixed shape: centres and inverse widths (the widths' reciprocals). */
typedef struct {
    uint8_t n_inputs;                                /**< input dimension = plant order n */
    uint8_t n_neurons;                               /**< H, 0..CTL_MAX_NEURONS */
    float centre[CTL_MAX_NEURONS][CTL_MAX_ORDER];    /**< c_ij, units of x_j */
    float inv_width[CTL_MAX_NEURONS][CTL_MAX_ORDER]; /**< 1 / sigma_ij, units of 1/x_j */
} rbf_net_t;

/** Number of regressor entries (and of weights), H + 1. */
unsigned rbf_size(const rbf_net_t *net);

/**
 * Gaussian regressor vector (5).
 * @param x   input, n_inputs values
 * @param xi  out: rbf_size(net) values in [0, 1] (a Gaussian far from its centre underflows
 *            to 0 in single precision), the last one is the bias input 1
 */
void rbf_regressor(const rbf_net_t *net, const float x[], float xi[]);

/** Network output theta^T xi (5). */
float rbf_dot(const float theta[], const float xi[], unsigned size);

#endif /* RBF_H */
