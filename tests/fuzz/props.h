/**
 * @file props.h
 * @brief Properties that hold for any accepted configuration, whatever the inputs: the
 *        command is finite within [u_min, u_max], den >= g_m, and every estimate stays in
 *        Omega_delta = [a - delta, b + delta].
 */
#ifndef FUZZ_PROPS_H
#define FUZZ_PROPS_H

#include <math.h>

#include "ctl.h"
#include "fuzz.h"

static inline void check_step(const ctl_t *c, const ctl_output_t *o)
{
    FUZZ_CHECK(isfinite(o->u) && (o->u >= c->p.u_min) && (o->u <= c->p.u_max));
    if (o->status == CTL_OK) {
        FUZZ_CHECK(o->den >= c->p.g_m);
    }
    const unsigned nf = ctl_theta_f_size(c);
    const unsigned ng = ctl_theta_g_size(c);
    for (unsigned i = 0U; i < nf; i++) {
        FUZZ_CHECK(c->theta_f[i] >= c->p.f.lower[i] - c->p.f.delta);
        FUZZ_CHECK(c->theta_f[i] <= c->p.f.upper[i] + c->p.f.delta);
    }
    for (unsigned i = 0U; i < ng; i++) {
        FUZZ_CHECK(c->theta_g[i] >= c->p.g.lower[i] - c->p.g.delta);
        FUZZ_CHECK(c->theta_g[i] <= c->p.g.upper[i] + c->p.g.delta);
    }
}

#endif /* FUZZ_PROPS_H */
