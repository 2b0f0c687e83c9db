/**
 * @file lateness.h
 * @brief Wake-up lateness histogram shared by the timer backends: 1 us bins, the last bin
 *        collects everything later. Integer arithmetic only (no double on the MCU).
 *
 * The caller owns the bins. lateness_add() is what the timer's wake-up path (an interrupt on
 * the MCU) calls; lateness_percentile() is for the reporting context and may see a histogram
 * that is one sample behind.
 */
#ifndef LATENESS_H
#define LATENESS_H

#include <stdint.h>

typedef struct {
    uint32_t *bins;   /**< n_bins counters, bin i = i us late */
    uint32_t n_bins;  /**< >= 1 */
    uint32_t total;   /**< samples added */
    uint32_t max_us;  /**< largest lateness seen, in us (not clipped: the bins are) */
} lateness_hist_t;

/** Start empty over bins[0..n_bins-1] (n_bins >= 1). */
void lateness_init(lateness_hist_t *h, uint32_t bins[], uint32_t n_bins);

/** Count one wake-up late_us after its deadline; early (negative) counts as 0. */
void lateness_add(lateness_hist_t *h, int64_t late_us);

/** The smallest lateness that per_mille/1000 of the samples do not exceed; 0 when empty or
 *  when per_mille > 1000. */
uint32_t lateness_percentile(const lateness_hist_t *h, uint32_t per_mille);

#endif /* LATENESS_H */
