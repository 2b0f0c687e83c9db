/**
 * @file law.h
 * @brief The control law of Theorem 1, eqs. (16)-(21), and the discrete switching mode's
 *        action (not in the paper), as pure functions.
 *
 * Each function computes one equation, or one step of the discrete mode; ctl.c composes them
 * once per period. The paper mode applies u_sw of (19) while |S| > S_LIM (switched_control);
 * the discrete mode (the default) applies discrete_switching() when the predicted |S| of the
 * next sample exceeds the aim (mismatch_estimate, predicted_metric).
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
 * Amplitude of the switching term (19), (1/g_m) (D_f sum M_fi + D_g sum M_gi |u_c|): the
 * paper's u_sw is -amplitude sat(S/Phi); the discrete mode uses it as a bound.
 */
float switching_amplitude(float u_c, float sum_mf, float sum_mg, float d_f, float d_g,
                          float g_m);

/**
 * What the model of u_c leaves out, estimated over the last period (discrete mode):
 * delta = (S - S_prev) / Ts - (model_prev + G v_prev), where model_prev = -K_S S_prev -
 * D sat(S_prev/Phi) is the rate (18) aims at, v_prev = u_prev - u_c,prev what was applied
 * beyond u_c, and G = sum_i M_gi >= g the g bound of (19). Using G, not the estimate theta_g,
 * keeps the estimate's loop stable for any g in the box (it contracts by 1 - g/G per period).
 */
float mismatch_estimate(float s, float s_prev, float model_prev, float v_prev, float g_hi,
                        float ts_s);

/**
 * S at the next sample under u_c alone (discrete mode): S + Ts (-K_S S - D sat(S/Phi) + delta).
 */
float predicted_metric(float s, float model, float delta, float ts_s);

/**
 * Discrete-time switching action (the "discrete" switching mode): when the predicted |S| of
 * the next sample exceeds the aim (ctl.c: S_LIM - (S_LIM - Phi) / 10, inside S_LIM), the
 * command that brings it back to the aim with the g bound G, limited to the amplitude of (19):
 * u_sw = -sign(pred) min((|pred| - aim) / (Ts G), amplitude); else 0 (not active).
 * A one-step (discrete equivalent control) reaching action, bounded by the paper's term.
 * There is no |S| > S_LIM gate: the term acts whenever |pred| > aim, whatever |S| is now.
 * @param active  out: true exactly when |pred| > aim (ctl.c also needs switching on)
 */
float discrete_switching(float pred, float aim, float ts_s, float g_hi, float amplitude,
                         bool *active);

/**
 * Total law (16) of the paper switching mode (CTL_SWITCHING_PAPER) only:
 * u = u_c + [|S| > S_LIM] u_sw, where enabled is false forces the indicator off. The discrete
 * mode (the default) does not call it: ctl.c adds u_sw to u_c whenever discrete_switching()
 * is active, with no |S| > S_LIM gate.
 * @param active  out: true when |S| > S_LIM and enabled: the switching term is applied
 */
float switched_control(float u_c, float u_sw, float s, float s_lim, bool enabled, bool *active);

#endif /* LAW_H */
