/**
 * @file ctl_math.h
 * @brief Small single-precision helpers shared by the control core.
 *
 * All functions are pure, reentrant and safe to call from an interrupt.
 */
#ifndef CTL_MATH_H
#define CTL_MATH_H

#include <stdbool.h>
#include <stddef.h>

#include "ctl_config.h"

/** Saturation sat(v) = clamp(v, -1, 1). NaN in gives NaN out. */
float ctl_sat(float v);

/** clamp(v, lo, hi) for lo <= hi. NaN in gives NaN out. */
float ctl_clampf(float v, float lo, float hi);

/** True when v is neither NaN nor infinite. */
bool ctl_is_finite(float v);

/** True when all count values of v are finite (true for count == 0). */
bool ctl_all_finite(const float v[], size_t count);

/** Binomial coefficient C(n, k) as a float, exact for n <= 24; 0 when k > n. */
float ctl_binomial(unsigned n, unsigned k);

#endif /* CTL_MATH_H */
