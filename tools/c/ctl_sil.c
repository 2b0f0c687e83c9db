/**
 * @file ctl_sil.c
 * @brief Software-in-the-loop shim: the firmware control core as a shared library for Python
 *        (ctypes). Host-side only; each handle owns one ctl_t.
 *
 * Step by step and deterministic: the same inputs give the same outputs, bit for bit.
 * Return codes are ctl_status_t values (0 ok, negative errors).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "ctl_record.h"
#include "params_json.h"

/** Opaque handle. */
typedef struct {
    ctl_t ctl;
    reference_t ref;
    char names[CTL_RECORD_MAX_COLUMNS][24];
} sil_t;

void *sil_open(const char *json_text, size_t len, char *err, size_t errlen);
void sil_close(void *h);
int sil_order(const void *h);
int sil_columns(const void *h);
const char *sil_column_name(const void *h, int i);
int sil_step(void *h, unsigned long long t_us, const double *x, const double *yd, double *record);
int sil_counters(const void *h, unsigned long long out[10]);
const char *sil_status_str(int status);
int sil_reference(const void *h, unsigned long long t_us, double *yd);

/** Create a controller from PARAMS.json text; NULL with a message in err on failure. */
void *sil_open(const char *json_text, size_t len, char *err, size_t errlen)
{
    static app_config_t cfg; /* host shim: one open at a time is all the callers need */
    if (!params_from_json(json_text, len, &cfg, err, errlen)) {
        return NULL;
    }
    const ctl_params_t p = cfg.ctl;
    sil_t *s = calloc(1U, sizeof *s);
    if (s == NULL) {
        (void)snprintf(err, errlen, "out of memory");
        return NULL;
    }
    s->ref = cfg.ref;
    const ctl_status_t st = ctl_init(&s->ctl, &p);
    if (st != CTL_OK) {
        (void)snprintf(err, errlen, "ctl_init: %s", ctl_status_str(st));
        free(s);
        return NULL;
    }
    for (unsigned i = 0U; i < ctl_record_columns(&s->ctl); i++) {
        (void)ctl_record_name(&s->ctl, i, s->names[i], sizeof s->names[i]);
    }
    return s;
}

void sil_close(void *h)
{
    free(h);
}

int sil_order(const void *h)
{
    return (int)((const sil_t *)h)->ctl.p.order;
}

int sil_columns(const void *h)
{
    return (int)ctl_record_columns(&((const sil_t *)h)->ctl);
}

const char *sil_column_name(const void *h, int i)
{
    const sil_t *s = h;
    return ((i >= 0) && ((unsigned)i < ctl_record_columns(&s->ctl))) ? s->names[i] : NULL;
}

/** One step; x has order values, yd order + 1, record sil_columns() values. */
int sil_step(void *h, unsigned long long t_us, const double *x, const double *yd, double *record)
{
    sil_t *s = h;
    const unsigned n = s->ctl.p.order;
    float xf[CTL_MAX_ORDER];
    float ydf[CTL_MAX_ORDER + 1];
    ctl_output_t out;
    for (unsigned i = 0U; i < n; i++) {
        xf[i] = (float)x[i];
    }
    for (unsigned i = 0U; i <= n; i++) {
        ydf[i] = (float)yd[i];
    }
    const ctl_status_t st = ctl_step(&s->ctl, (uint64_t)t_us, xf, ydf, &out);
    (void)ctl_record_values(&s->ctl, (double)t_us * 1e-6, &out, record);
    return (int)st;
}

/** Counters in the order of ctl_counters_t. */
int sil_counters(const void *h, unsigned long long out[10])
{
    ctl_record_counters(&((const sil_t *)h)->ctl, out);
    return 10;
}

/** The firmware's reference y_d^(0..n) at t_us (the same code the firmware runs). */
int sil_reference(const void *h, unsigned long long t_us, double *yd)
{
    const sil_t *s = h;
    float ydf[CTL_MAX_ORDER + 1];
    reference_derivatives(&s->ref, (uint64_t)t_us, s->ctl.p.order, ydf);
    for (unsigned i = 0U; i <= s->ctl.p.order; i++) {
        yd[i] = (double)ydf[i];
    }
    return (int)s->ctl.p.order + 1;
}

const char *sil_status_str(int status)
{
    return ctl_status_str((ctl_status_t)status);
}
