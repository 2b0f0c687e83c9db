/**
 * @file actuator.h
 * @brief Actuator limits applied after the control law: magnitude, then slew rate.
 *
 * The magnitude limit bounds u_min <= u(k) <= u_max (a symmetric range, u_min = -u_max, is
 * the usual |u(k)| <= u_max; a one-sided actuator has u_min = 0); the slew limit then bounds
 * |u(k) - u(k-1)| <= slew_per_s * Ts. Because u(k-1) is itself within the range, the result
 * meets both. A flag is set for each limit that moved the value it was given.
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
    float u;           /**< command to apply */
    bool mag_limited;  /**< the magnitude limit changed the command */
    bool slew_limited; /**< the slew-rate limit changed the command */
} actuator_output_t;

/**
 * Apply the magnitude limit then the slew-rate limit.
 * @param u_cmd   command from the law (finite)
 * @param u_prev  command applied in the previous period, in [u_min, u_max]
 * @param ts_s    period in seconds, > 0
 */
actuator_output_t actuator_limit(const actuator_limits_t *lim, float u_cmd, float u_prev,
                                 float ts_s);

#endif /* ACTUATOR_H */
