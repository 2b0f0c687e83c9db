/** @file lateness.c @brief Wake-up lateness histogram (see lateness.h). */
#include "lateness.h"

void lateness_init(lateness_hist_t *h, uint32_t bins[], uint32_t n_bins)
{
    h->bins = bins;
    h->n_bins = n_bins;
    h->total = 0U;
    h->max_us = 0U;
    for (uint32_t i = 0U; i < n_bins; i++) {
        bins[i] = 0U;
    }
}

void lateness_add(lateness_hist_t *h, int64_t late_us)
{
    const uint32_t last = h->n_bins - 1U;
    const uint32_t bin = (late_us < 0) ? 0U : ((late_us >= (int64_t)last) ? last : (uint32_t)late_us);
    h->bins[bin]++;
    h->total++;
    /* the maximum is the true one (a 25 ms stall reads 25000, not the last bin's 19999) */
    const uint32_t late = (late_us < 0) ? 0U : ((late_us > (int64_t)UINT32_MAX) ? UINT32_MAX
                                                                             : (uint32_t)late_us);
    if (late > h->max_us) {
        h->max_us = late;
    }
}

uint32_t lateness_percentile(const lateness_hist_t *h, uint32_t per_mille)
{
    /* want = ceil(total * q), at least 1 sample; total = 1000 a + b splits it into 32-bit
     * divisions (a 64-bit one links 700 B of __udivmoddi4 on the MCU). Above 1000 per mille
     * no bin holds that many samples: 0, as the 64-bit form gave. */
    if (per_mille > 1000U) {
        return 0U;
    }
    const uint64_t want = ((uint64_t)(h->total / 1000U) * per_mille) +
                          ((((h->total % 1000U) * per_mille) + 999U) / 1000U);
    uint64_t acc = 0U;
    for (uint32_t i = 0U; i < h->n_bins; i++) {
        acc += h->bins[i];
        if ((acc >= want) && (acc > 0U)) {
            return i;
        }
    }
    return 0U;
}
