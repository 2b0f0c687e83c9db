/** @file actuator.c @brief Actuator limits, see actuator.h. */
#include "actuator.h"

actuator_output_t actuator_limit(const actuator_limits_t *lim, float u_cmd, float u_prev,
                                 float ts_s)
{
    actuator_output_t out;
    const float step = lim->slew_per_s * ts_s;
    float u = u_cmd;

    out.mag_limited = false;
    out.slew_limited = false;
    out.jumped = false;
    if (u > lim->u_max) {
        u = lim->u_max;
        out.mag_limited = true;
    } else if (u < lim->u_min) {
        u = lim->u_min;
        out.mag_limited = true;
    } else {
        /* within the magnitude limit */
    }
    if (u > (u_prev + step)) {
        u = u_prev + step;
        out.slew_limited = true;
    } else if (u < (u_prev - step)) {
        u = u_prev - step;
        out.slew_limited = true;
    } else {
        /* within the slew limit */
    }
    /* only when u_prev is more than a step outside a narrowed range: the range wins */
    if ((u > lim->u_max) || (u < lim->u_min)) {
        u = (u > lim->u_max) ? lim->u_max : lim->u_min;
        out.mag_limited = true;
        out.jumped = true;
    }
    out.u = u;
    return out;
}
