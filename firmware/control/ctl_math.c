/** @file ctl_math.c @brief Single-precision helpers, see ctl_math.h. */
#include "ctl_math.h"

#include <math.h>

float ctl_sat(float v)
{
    return ctl_clampf(v, -1.0f, 1.0f);
}

float ctl_clampf(float v, float lo, float hi)
{
    float r = v;
    if (v < lo) {
        r = lo;
    } else if (v > hi) {
        r = hi;
    } else {
        /* inside, or NaN: returned unchanged */
    }
    return r;
}

bool ctl_is_finite(float v)
{
    return isfinite(v) != 0;
}

bool ctl_all_finite(const float v[], size_t count)
{
    bool ok = true;
    for (size_t i = 0U; i < count; i++) {
        ok = ok && ctl_is_finite(v[i]);
    }
    return ok;
}

float ctl_binomial(unsigned n, unsigned k)
{
    float r = 0.0f;
    if (k <= n) {
        r = 1.0f;
        for (unsigned i = 1U; i <= k; i++) {
            r = r * (float)(n - k + i) / (float)i;
        }
    }
    return r;
}
