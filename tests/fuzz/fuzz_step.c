/** @file fuzz_step.c @brief ctl_step with random valid configurations: the input bytes scale
 *  the shipped controller's parameters (order, gains, boxes, bands, limits, g sign) and then
 *  give the states and references; every accepted configuration must keep the properties
 *  of props.h on every step, whatever the states. */
#include <string.h>

#define FUZZ_WITH_PAPER_CONFIG
#include "props.h"

/* The next input byte as a float in [lo, hi] on a log scale; 0.5 when the input is spent. */
static float take(const uint8_t *data, size_t size, size_t *at, float lo, float hi)
{
    const float u = (*at < size) ? ((float)data[*at] / 255.0f) : 0.5f;
    (*at)++;
    return lo * powf(hi / lo, u);
}

static float take_signed(const uint8_t *data, size_t size, size_t *at, float mag)
{
    const float u = (*at < size) ? ((float)data[*at] / 127.5f - 1.0f) : 0.0f;
    (*at)++;
    return mag * u * fabsf(u) * fabsf(u);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static ctl_t c;
    ctl_params_t p = paper_config()->ctl;
    size_t at = 0U;
    p.order = (uint8_t)(1U + ((size > 0U) ? (data[0] % CTL_MAX_ORDER) : 1U));
    at = 1U;
    p.lambda = take(data, size, &at, 1e-3f, 1e3f);
    p.k_s = take(data, size, &at, 1e-3f, 1e4f);
    p.phi = take(data, size, &at, 1e-5f, 1.0f);
    p.s_lim = p.phi * take(data, size, &at, 1.01f, 100.0f);
    p.g_m = take(data, size, &at, 1e-8f, 10.0f);
    p.d = take(data, size, &at, 1e-6f, 100.0f);
    p.d_f = take(data, size, &at, 1e-6f, 10.0f);
    p.d_g = take(data, size, &at, 1e-8f, 1.0f);
    p.u_max = take(data, size, &at, 1e-3f, 1e4f);
    p.slew_per_s = take(data, size, &at, 1e-1f, 1e7f);
    p.antiwindup = ((at < size) && ((data[at] & 1U) != 0U)) ? CTL_ANTIWINDUP_NONE
                                                           : CTL_ANTIWINDUP_FREEZE;
    at++;
    p.switching = (at < size) && ((data[at] & 2U) != 0U);
    at++;
    for (unsigned i = 0U; i < (unsigned)p.f.n_neurons; i++) {
        for (unsigned j = 0U; j < (unsigned)CTL_MAX_ORDER; j++) {
            p.f.centre[i][j] = p.f.centre[i][j % 2U];
            p.f.sigma[i][j] = p.f.sigma[i][j % 2U];
        }
    }
    const float fscale = take(data, size, &at, 1e-2f, 1e3f);
    for (unsigned i = 0U; i <= (unsigned)p.f.n_neurons; i++) {
        p.f.lower[i] *= fscale;
        p.f.upper[i] *= fscale;
        p.f.theta0[i] *= fscale;
        p.f.gamma[i] = take(data, size, &at, 1e-2f, 1e6f);
    }
    p.f.delta = take(data, size, &at, 1e-4f, 1e3f);
    /* a g box of either sign (A7), [lo, lo * span], with theta0 inside */
    const float glo = take(data, size, &at, 1e-3f, 100.0f);
    const float ghi = glo * take(data, size, &at, 1.0f, 100.0f);
    const float sign = ((at < size) && ((data[at] & 1U) != 0U)) ? -1.0f : 1.0f;
    at++;
    p.g.lower[0] = (sign > 0.0f) ? glo : -ghi;
    p.g.upper[0] = (sign > 0.0f) ? ghi : -glo;
    p.g.theta0[0] = 0.5f * (p.g.lower[0] + p.g.upper[0]);
    p.g.delta = glo * take(data, size, &at, 1e-3f, 0.99f);
    p.g.gamma[0] = take(data, size, &at, 1e-2f, 1e6f);
    /* the actuator as it is: a range from [-u_max, u_max] to one-sided [0, u_max], and
     * either input sign (taken last, so the corpus's earlier bytes keep their meaning) */
    p.u_min = -p.u_max * take(data, size, &at, 0.0f, 1.0f);
    p.input_sign = ((at < size) && ((data[at] & 1U) != 0U)) ? -1.0f : 1.0f;
    at++;
    if (ctl_init(&c, &p) != CTL_OK) {
        return 0; /* rejected configurations are the validator's business (fuzz_params) */
    }
    float x[CTL_MAX_ORDER];
    float yd[CTL_MAX_ORDER + 1];
    for (uint64_t k = 1U; at < size; k++) {
        for (unsigned i = 0U; i < (unsigned)CTL_MAX_ORDER; i++) {
            x[i] = take_signed(data, size, &at, 50.0f);
        }
        for (unsigned i = 0U; i <= (unsigned)CTL_MAX_ORDER; i++) {
            yd[i] = take_signed(data, size, &at, 50.0f);
        }
        ctl_output_t o;
        (void)ctl_step(&c, k * 1000U, x, yd, &o);
        check_step(&c, &o);
    }
    return 0;
}
