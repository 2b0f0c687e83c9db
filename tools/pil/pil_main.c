/**
 * @file pil_main.c
 * @brief Processor-in-the-loop: the firmware control core on the Cortex-M4F (qemu
 *        netduinoplus2) over recorded input vectors, every output compared with the host
 *        build's outputs for the same vectors. Prints the result by semihosting and exits
 *        0 (all within tolerance), 1 (a mismatch) or 2 (the parameters were rejected).
 *
 * Instructions per step: run under qemu's -icount shift=0, the virtual clock advances 1 ns
 * per guest instruction, and qemu's TIM5 counts 1 per ns with prescaler 0 (qemu clocks the
 * STM32 timers at 1 GHz). TIM5 read before and after each ctl_step() therefore counts the
 * step's instructions; a calibration loop of known length checks that, and prints what one
 * count is worth. (On a board TIM5 would count APB1 timer cycles instead.)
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
#include "stm32f4.h"

/* TIM5 free-running at the timer clock (qemu: 1 count per instruction under -icount 0). */
static void counter_start(void)
{
    RCC->APB1ENR |= RCC_APB1ENR_TIM5;
    TIM5->PSC = 0U;
    TIM5->ARR = 0xFFFFFFFFUL;
    TIM5->EGR = TIM_EGR_UG;
    TIM5->CR1 = TIM_CR1_CEN;
}

/* Counts of a loop of 1 + 2 n instructions (mov, then subs/bne per pass), less the cost of
 * the two counter reads. */
static uint32_t calibrate(uint32_t n)
{
    const uint32_t t0 = TIM5->CNT;
    const uint32_t t1 = TIM5->CNT;
    __asm__ volatile("mov r0, %0\n1:\n\tsubs r0, #1\n\tbne 1b" ::"r"(n) : "r0", "cc");
    const uint32_t t2 = TIM5->CNT;
    return (t2 - t1) - (t1 - t0);
}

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
    counter_start();
    const uint32_t cal_n = 10000U;
    const uint32_t cal = calibrate(cal_n);
    const uint32_t t_a = TIM5->CNT;
    const uint32_t t_b = TIM5->CNT;
    const uint32_t read_cost = t_b - t_a;
    uint32_t step_min = UINT32_MAX;
    uint32_t step_max = 0U;
    uint64_t step_sum = 0U;
    for (unsigned k = 0U; k < pil_steps; k++) {
        ctl_output_t o;
        const uint32_t t0 = TIM5->CNT;
        (void)ctl_step(&ctl, pil_in[k].t_us, pil_in[k].x, pil_in[k].yd, &o);
        const uint32_t t1 = TIM5->CNT;
        const uint32_t d = (t1 - t0) - read_cost;
        step_min = (d < step_min) ? d : step_min;
        step_max = (d > step_max) ? d : step_max;
        step_sum += d;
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
    (void)snprintf(line, sizeof line, "pil: calibration: a loop of %u instructions counted %u\n",
                   (unsigned)(1U + 2U * cal_n), (unsigned)cal);
    semihost_write(line);
    (void)snprintf(line, sizeof line, "pil: instructions per ctl_step (qemu -icount): min %u, "
                   "mean %u, max %u over %u steps\n", (unsigned)step_min,
                   (unsigned)(step_sum / pil_steps), (unsigned)step_max, pil_steps);
    semihost_write(line);
    semihost_exit((bad == 0U) ? 0 : 1);
}
