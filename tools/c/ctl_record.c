/** @file ctl_record.c @brief Recorded step layout, see ctl_record.h. */
#include "ctl_record.h"

#include <stdio.h>

static const char *const fixed_head[] = {"t",      "u",     "u_law", "u_c",  "u_sw",  "S",
                                         "S_delta", "f_hat", "den",   "flags", "status"};
static const char *const fixed_tail[] = {"clamps_f", "clamps_g", "rejected"};
#define N_HEAD (sizeof fixed_head / sizeof fixed_head[0])
#define N_TAIL (sizeof fixed_tail / sizeof fixed_tail[0])

unsigned ctl_record_columns(const ctl_t *c)
{
    return (unsigned)(N_HEAD + N_TAIL) + ctl_theta_f_size(c) + ctl_theta_g_size(c);
}

int ctl_record_name(const ctl_t *c, unsigned i, char *buf, size_t len)
{
    const unsigned nf = ctl_theta_f_size(c);
    const unsigned ng = ctl_theta_g_size(c);
    int ok = 1;
    if (i < N_HEAD) {
        (void)snprintf(buf, len, "%s", fixed_head[i]);
    } else if (i < (N_HEAD + nf)) {
        (void)snprintf(buf, len, "theta_f_%u", i - (unsigned)N_HEAD);
    } else if (i < (N_HEAD + nf + ng)) {
        (void)snprintf(buf, len, "theta_g_%u", i - (unsigned)N_HEAD - nf);
    } else if (i < ctl_record_columns(c)) {
        (void)snprintf(buf, len, "%s", fixed_tail[i - (unsigned)N_HEAD - nf - ng]);
    } else {
        ok = 0;
    }
    return ok;
}

unsigned ctl_record_values(const ctl_t *c, double t_s, const ctl_output_t *o, double vals[])
{
    unsigned k = 0U;
    vals[k++] = t_s;
    vals[k++] = (double)o->u;
    vals[k++] = (double)o->u_law;
    vals[k++] = (double)o->u_c;
    vals[k++] = (double)o->u_sw;
    vals[k++] = (double)o->s;
    vals[k++] = (double)o->s_delta;
    vals[k++] = (double)o->f_hat;
    vals[k++] = (double)o->den;
    vals[k++] = (double)o->flags;
    vals[k++] = (double)o->status;
    for (unsigned i = 0U; i < ctl_theta_f_size(c); i++) {
        vals[k++] = (double)c->theta_f[i];
    }
    for (unsigned i = 0U; i < ctl_theta_g_size(c); i++) {
        vals[k++] = (double)c->theta_g[i];
    }
    vals[k++] = (double)c->count.clamps_f;
    vals[k++] = (double)c->count.clamps_g;
    vals[k++] = (double)c->count.rejected_nonfinite + (double)c->count.rejected_time +
                (double)c->count.numeric_faults;
    return k;
}

void ctl_record_counters(const ctl_t *c, unsigned long long out[10])
{
    const ctl_counters_t *k = &c->count;
    const uint32_t v[10] = {k->steps,           k->rejected_nonfinite, k->rejected_time,
                            k->numeric_faults,  k->clamps_f,           k->clamps_g,
                            k->switching_steps, k->mag_limited_steps,  k->slew_limited_steps,
                            k->frozen_steps};
    for (unsigned i = 0U; i < 10U; i++) {
        out[i] = v[i];
    }
}
