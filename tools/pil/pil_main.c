/**
 * @file pil_main.c
 * @brief Processor-in-the-loop: the firmware control core on the Cortex-M4F (qemu
 *        netduinoplus2) over recorded input vectors, every output compared with the host
 *        build's outputs for the same vectors. Prints the result by semihosting and exits
 *        0 (all within tolerance), 1 (a mismatch) or 2 (the parameters were rejected).
 *
 * Tolerance: |target - host| <= 1e-4 * (|host| + scale), scale = the column's largest |host|
 * value. Both builds use single precision with -ffp-contract=off, but expf() comes from
 * newlib here and glibc on the host and may differ by an ulp, which the adaptation carries on.
 */
#include <math.h>
#include <stdio.h>

#include "ctl.h"
#include "pil_vectors.h"
#include "semihost.h"

#define N_COLS 6U
static const char *const names[N_COLS] = {"u", "u_c", "u_sw", "S", "theta_f", "theta_g"};

static float column_value(const pil_out_t *o, unsigned col, unsigned i)
{
    const float v[4] = {o->u, o->u_c, o->u_sw, o->s};
    return (col < 4U) ? v[col] : ((col == 4U) ? o->theta_f[i] : o->theta_g[i]);
}

int main(void)
{
    static ctl_t ctl;
    char line[160];
    float scale[N_COLS] = {0};
    float worst[N_COLS] = {0};
    unsigned bad = 0U;
    const ctl_status_t st = ctl_init(&ctl, &pil_params);
    if (st != CTL_OK) {
        semihost_write("pil: parameters rejected on the target: ");
        semihost_write(ctl_status_str(st));
        semihost_write("\n");
        semihost_exit(2);
    }
    const unsigned nf = ctl_theta_f_size(&ctl);
    const unsigned ng = ctl_theta_g_size(&ctl);
    const unsigned width[N_COLS] = {1U, 1U, 1U, 1U, nf, ng};
    for (unsigned k = 0U; k < pil_steps; k++) {
        for (unsigned c = 0U; c < N_COLS; c++) {
            for (unsigned i = 0U; i < width[c]; i++) {
                scale[c] = fmaxf(scale[c], fabsf(column_value(&pil_expect[k], c, i)));
            }
        }
    }
    for (unsigned k = 0U; k < pil_steps; k++) {
        ctl_output_t o;
        (void)ctl_step(&ctl, pil_in[k].t_us, pil_in[k].x, pil_in[k].yd, &o);
        pil_out_t got;
        got.u = o.u;
        got.u_c = o.u_c;
        got.u_sw = o.u_sw;
        got.s = o.s;
        for (unsigned i = 0U; i < nf; i++) {
            got.theta_f[i] = ctl.theta_f[i];
        }
        for (unsigned i = 0U; i < ng; i++) {
            got.theta_g[i] = ctl.theta_g[i];
        }
        for (unsigned c = 0U; c < N_COLS; c++) {
            for (unsigned i = 0U; i < width[c]; i++) {
                const float want = column_value(&pil_expect[k], c, i);
                const float err = fabsf(column_value(&got, c, i) - want);
                worst[c] = fmaxf(worst[c], err);
                if (!(err <= 1e-4f * (fabsf(want) + scale[c]))) {
                    if (bad < 5U) {
                        (void)snprintf(line, sizeof line, "pil: step %u %s[%u]: target %.9g, "
                                       "host %.9g\n", k, names[c], i,
                                       (double)column_value(&got, c, i), (double)want);
                        semihost_write(line);
                    }
                    bad++;
                }
            }
        }
    }
    (void)snprintf(line, sizeof line, "pil: %u steps of %s on the Cortex-M4F, %u outputs out of "
                   "tolerance\n", pil_steps, pil_source, bad);
    semihost_write(line);
    for (unsigned c = 0U; c < N_COLS; c++) {
        (void)snprintf(line, sizeof line, "pil:   %-8s max |target - host| %.3g (largest |host| "
                       "%.3g)\n", names[c], (double)worst[c], (double)scale[c]);
        semihost_write(line);
    }
    semihost_exit((bad == 0U) ? 0 : 1);
}
