/**
 * @file law.h
 * @brief The control law of Theorem 1, eqs. (16)-(21), as pure functions.
 *
 * Each function computes one equation; ctl.c composes them once per period.
 * All are pure, reentrant and safe to call from an interrupt.
 * Units: u in actuator units, S in units of y^(n-1), g_m in (units of y^(n)) per actuator unit.
 */
#ifndef LAW_H
#define LAW_H

#include <stdbool.h>

/**
 * Correction vector C, eqs. (20)-(21):
 * rho_i = [theta_gi xi_gi <= g_m], C_i = rho_i (g_m - theta_gi xi_gi) / theta_gi.
 * Then theta_gi (xi_gi + C_i) >= g_m for every i.
 * @param theta_g  estimates, none zero (guaranteed by the validated g-box, A7)
 * @param xi_g     applied g regressor
 * @param c        out: count values
 */
void correction_vector(const float theta_g[], const float xi_g[], float g_m, unsigned count,
                       float c[]);

/**
 * Denominator of u_c in (18): theta_g^T (xi_g + C) with C from (20), evaluated as
 * sum_i max(theta_gi xi_gi, g_m) (the same value in exact arithmetic). Every term is >= g_m,
 * so the result is >= g_m > 0 in floating point too (or +Inf on overflow), for any count >= 1.
 */
float control_denominator(const float theta_g[], const float xi_g[], float g_m, unsigned count);

/**
 * Adaptive control term u_c, eq. (18) with the erratum applied (D sat(S/Phi) in the numerator):
 * u_c = (-f_hat - K_S S - k^T e + y_d^(n) - D sat(S/Phi)) / den.
 * @param f_hat  theta_f^T xi_f, the estimate of f(x)
 * @param den    control_denominator(), >= g_m > 0
 */
float adaptive_control(float f_hat, float s, float kte, float yd_n, float den, float k_s,
                       float d_bound, float phi);

/**
 * Sum of parameter bounds M_i = max(|a_i|, |b_i|) over a box, used by (19).
 */
float parameter_bound_sum(const float lower[], const float upper[], unsigned count);

/**
 * Switching term u_sw, eq. (19):
 * u_sw = -(1/g_m) (D_f sum M_fi + D_g sum M_gi |u_c|) sat(S/Phi).
 */
float switching_control(float u_c, float s, float phi, float sum_mf, float sum_mg, float d_f,
                        float d_g, float g_m);

/**
 * Total law (16): u = u_c + [|S| > S_LIM] u_sw, where enabled is false forces the indicator off.
 * @param active  out: true when the switching term is applied this period
 */
float switched_control(float u_c, float u_sw, float s, float s_lim, bool enabled, bool *active);

#endif /* LAW_H */
