/**
 * @file tuning.h
 * @brief Retuning a running controller: the gains and limits that may change between two
 *        periods (what XCP calibrates), checked as a whole before they take effect.
 *
 * A ctl_tuning_t holds only what can change without restarting the controller: the law's
 * gains and bounds, the actuator limits, the safe output and the adaptation gains. The
 * structure (order, Ts, the networks' centres, widths, boxes and bands, g_m) and the switches
 * (adapt, switching and its mode, the anti-windup policy, safe_hold_periods, safe_jump) stay
 * as ctl_init() set them, so the estimates stay valid. A retune keeps the estimates, the last
 * command, the clock and the counters; it restarts the discrete switching action's history,
 * which was computed with the old gains. A range [u_min, u_max] narrowed under the last
 * command is met from the next period on every output path (ctl_step, ctl_safe_step,
 * ctl_hold): at the slew limit where the range is within one slew step of the command,
 * else at once to the range's nearest end, flagged CTL_FLAG_JUMP (ctl.h, "Retuned limits");
 * the check keeps u_safe within the new range (CTL_ERR_SAFE_OUTPUT).
 * Call from the control context only (the one that runs ctl_step), never from an interrupt
 * that can preempt ctl_step: the check swaps the candidate in place and back.
 */
#ifndef TUNING_H
#define TUNING_H

#include "ctl.h"

/** The gains and limits a running controller can take, in ctl_params_t's units. */
typedef struct {
    float lambda;       /**< 1/s, >= 0 */
    float k_s;          /**< 1/s, > 0 */
    float phi;          /**< units of S, > 0 */
    float s_lim;        /**< > phi */
    float d;            /**< >= 0 */
    float d_f;          /**< >= 0 */
    float d_g;          /**< >= 0 */
    float u_min;        /**< actuator units, < u_max; may exclude the last command */
    float u_max;        /**< actuator units, > 0; may exclude the last command */
    float slew_per_s;   /**< actuator units/s, > 0 */
    float u_safe;       /**< in [u_min, u_max] */
    float gamma_f[CTL_MAX_THETA]; /**< > 0 for the used entries */
    float gamma_g[CTL_MAX_THETA];
} ctl_tuning_t;

/** The tuning fields of p. */
void ctl_tuning_get(const ctl_params_t *p, ctl_tuning_t *t);

/** Would c accept t? ctl_validate_at() of c's parameters with t in place; c is unchanged.
 *  @param where out, may be NULL: the field at fault */
ctl_status_t ctl_tuning_check(ctl_t *c, const ctl_tuning_t *t, ctl_where_t *where);

/** Check t as ctl_tuning_check() does and, when it is accepted, run on it from the next
 *  ctl_step() on (see the file comment). Returns CTL_OK or the error (c unchanged). */
ctl_status_t ctl_retune(ctl_t *c, const ctl_tuning_t *t);

#endif /* TUNING_H */
