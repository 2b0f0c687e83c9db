/**
 * @file actuator.h
 * @brief Actuator limits applied after the control law: magnitude, then slew rate, then the
 *        range again for a last command outside it (a range narrowed by calibration).
 *
 * The magnitude limit bounds u_min <= u(k) <= u_max (a symmetric range, u_min = -u_max, is
 * the usual |u(k)| <= u_max; a one-sided actuator has u_min = 0); the slew limit then bounds
 * |u(k) - u(k-1)| <= slew_per_s * Ts. When u(k-1) is within the range, the result meets both
 * and the last stage does nothing.
 *
 * When u(k-1) is outside the range (the limits were narrowed since it was applied, by a
 * retune: XCP calibration), the range wins: the result is always within [u_min, u_max].
 * If u(k-1) is within one slew step of the range, the slew limit is met too. If it is
 * further, no value meets both: the result is the end of the range nearest u(k-1) (the
 * smallest move that meets the range), a move of more than one slew step, and jumped says
 * so (with mag_limited and slew_limited, both of which acted). The next period slews on from
 * there. A flag is set for each limit that moved the value it was given.
 * Pure and reentrant; safe to call from an interrupt.
 */
#ifndef ACTUATOR_H
#define ACTUATOR_H

#include <stdbool.h>

/** Limits of one actuator. */
typedef struct {
    float u_min;      /**< lower limit, < u_max, actuator units */
    float u_max;      /**< upper limit, actuator units */
    float slew_per_s; /**< slew-rate limit, > 0, actuator units per second */
} actuator_limits_t;

/** Limited command and which limit changed it. */
typedef struct {
    float u;           /**< command to apply, within [u_min, u_max] */
    bool mag_limited;  /**< the magnitude limit changed the command */
    bool slew_limited; /**< the slew-rate limit changed the command */
    bool jumped;       /**< u_prev was more than one slew step outside the range: u is the
                            range's end nearest u_prev, |u - u_prev| > slew_per_s * ts_s
                            (mag_limited and slew_limited are set too) */
} actuator_output_t;

/**
 * Apply the magnitude limit, the slew-rate limit, and the range to a last command outside
 * it (see the file comment).
 * @param u_cmd   command (finite; the law's, or the command to hold, or a target to move to)
 * @param u_prev  command applied in the previous period (finite; outside [u_min, u_max]
 *                only after the range was narrowed)
 * @param ts_s    period in seconds, > 0
 * @return the command within [u_min, u_max] and the flags
 */
actuator_output_t actuator_limit(const actuator_limits_t *lim, float u_cmd, float u_prev,
                                 float ts_s);

#endif /* ACTUATOR_H */
