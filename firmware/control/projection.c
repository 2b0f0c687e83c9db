/** @file projection.c @brief Smooth gradient projection, see projection.h. */
#include "projection.h"

/* Proj(theta, tau)_i, (11) */
float smooth_projection(float theta, float tau, float a, float b, float delta)
{
    float rate = tau;
    if ((theta > b) && (tau > 0.0f)) {
        rate = (1.0f + (b - theta) / delta) * tau;
    } else if ((theta < a) && (tau < 0.0f)) {
        rate = (1.0f + (theta - a) / delta) * tau;
    } else {
        /* inside the box, or moving back towards it: the plain gradient */
    }
    return rate;
}

/* theta(k+1) = theta(k) + Ts Proj(theta(k), tau(k)), (10) discretised, clamped to Omega_delta */
unsigned projection_euler_step(float theta[], const float tau[], const float a[],
                               const float b[], float delta, unsigned count, float ts_s)
{
    unsigned clamps = 0U;
    for (unsigned i = 0U; i < count; i++) {
        const float lo = a[i] - delta;
        const float hi = b[i] + delta;
        float next = theta[i] + ts_s * smooth_projection(theta[i], tau[i], a[i], b[i], delta);
        if (next > hi) {
            next = hi;
            clamps++;
        } else if (next < lo) {
            next = lo;
            clamps++;
        } else {
            /* inside Omega_delta */
        }
        theta[i] = next;
    }
    return clamps;
}
