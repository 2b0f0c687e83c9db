/** @file tuning.c @brief Retuning a running controller, see tuning.h. */
#include "tuning.h"

#include <string.h>

void ctl_tuning_get(const ctl_params_t *p, ctl_tuning_t *t)
{
    t->lambda = p->lambda;
    t->k_s = p->k_s;
    t->phi = p->phi;
    t->s_lim = p->s_lim;
    t->d = p->d;
    t->d_f = p->d_f;
    t->d_g = p->d_g;
    t->u_min = p->u_min;
    t->u_max = p->u_max;
    t->slew_per_s = p->slew_per_s;
    t->u_safe = p->u_safe;
    memcpy(t->gamma_f, p->f.gamma, sizeof t->gamma_f);
    memcpy(t->gamma_g, p->g.gamma, sizeof t->gamma_g);
}

static void tuning_put(ctl_params_t *p, const ctl_tuning_t *t)
{
    p->lambda = t->lambda;
    p->k_s = t->k_s;
    p->phi = t->phi;
    p->s_lim = t->s_lim;
    p->d = t->d;
    p->d_f = t->d_f;
    p->d_g = t->d_g;
    p->u_min = t->u_min;
    p->u_max = t->u_max;
    p->slew_per_s = t->slew_per_s;
    p->u_safe = t->u_safe;
    memcpy(p->f.gamma, t->gamma_f, sizeof t->gamma_f);
    memcpy(p->g.gamma, t->gamma_g, sizeof t->gamma_g);
}

ctl_status_t ctl_tuning_check(ctl_t *c, const ctl_tuning_t *t, ctl_where_t *where)
{
    ctl_status_t st = CTL_ERR_NULL;
    if ((c != NULL) && (t != NULL)) {
        ctl_tuning_t old;
        ctl_tuning_get(&c->p, &old);
        tuning_put(&c->p, t);
        st = ctl_validate_at(&c->p, where);
        tuning_put(&c->p, &old);
    }
    return st;
}

ctl_status_t ctl_retune(ctl_t *c, const ctl_tuning_t *t)
{
    const ctl_status_t st = ctl_tuning_check(c, t, NULL);
    if (st == CTL_OK) {
        tuning_put(&c->p, t);
        metric_coeffs_init(&c->metric, c->p.order, c->p.lambda);
        c->sw_valid = false;
    }
    return st;
}
