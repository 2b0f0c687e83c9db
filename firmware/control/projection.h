/**
 * @file projection.h
 * @brief Smooth gradient projection (10)-(11) and its forward-Euler step with the
 *        Omega_delta safety clamp.
 *
 * Box Omega = {a_i <= theta_i <= b_i}, band delta > 0, Omega_delta = [a - delta, b + delta].
 * In continuous time theta stays in Omega_delta; one Euler step of length Ts can jump across
 * the band, so the step clamps to Omega_delta and counts each clamp (a clamp means the step
 * Ts * gamma * |tau| was too large against delta: a configuration problem to report).
 * Pure and reentrant; safe to call from an interrupt.
 */
#ifndef PROJECTION_H
#define PROJECTION_H

#include <stdint.h>

/**
 * Smooth projection of one adaptation rate (11).
 * @param theta  current estimate
 * @param tau    unprojected rate (gamma_i times the regressor term), units of theta per second
 * @param a,b    box bounds, a <= b
 * @param delta  band width, > 0
 * @return the projected rate theta'
 */
float smooth_projection(float theta, float tau, float a, float b, float delta);

/**
 * One forward-Euler step theta += ts * Proj(theta, tau) for count entries, then the clamp
 * to Omega_delta.
 * @param theta  in/out estimates, each in Omega_delta on entry
 * @param tau    unprojected rates, all finite (the caller checks)
 * @param a,b    box bounds per entry
 * @param delta  band width, > 0
 * @param ts_s   step length in seconds, > 0
 * @return the number of entries that the safety clamp moved (0 in a well-tuned loop)
 */
unsigned projection_euler_step(float theta[], const float tau[], const float a[],
                               const float b[], float delta, unsigned count, float ts_s);

#endif /* PROJECTION_H */
