/** @file bxcan_timing.c @brief bxCAN bit timing (see bxcan_timing.h). */
#include "bxcan_timing.h"

#define SAMPLE_TARGET_PERMILLE 875U

hal_status_t bxcan_timing(uint32_t pclk1_hz, uint32_t bitrate_bps, bxcan_timing_t *t)
{
    uint32_t best_err = UINT32_MAX;
    if ((pclk1_hz == 0U) || (bitrate_bps == 0U)) {
        return HAL_ERR_ARG;
    }
    /* Most quanta first: on a tie the finer resolution wins. */
    for (uint32_t tq = 25U; tq >= 8U; tq--) {
        /* bitrate tq > pclk1 leaves no prescaler; below it the product fits 32 bits (no
         * 64-bit division, which links 700 B of __udivmoddi4) */
        if (bitrate_bps > (pclk1_hz / tq)) {
            continue;
        }
        const uint32_t per_bit = bitrate_bps * tq;
        if ((pclk1_hz % per_bit) != 0U) {
            continue;
        }
        const uint32_t brp = pclk1_hz / per_bit;
        if ((brp < 1U) || (brp > 1024U)) {
            continue;
        }
        for (uint32_t ts2 = 1U; ts2 <= 8U; ts2++) {
            const uint32_t ts1 = tq - 1U - ts2;
            if ((ts1 < 1U) || (ts1 > 16U)) {
                continue;
            }
            const uint32_t sp = (1000U * (1U + ts1) + tq / 2U) / tq;
            const uint32_t err = (sp > SAMPLE_TARGET_PERMILLE) ? sp - SAMPLE_TARGET_PERMILLE
                                                               : SAMPLE_TARGET_PERMILLE - sp;
            if (err < best_err) {
                best_err = err;
                t->brp = (uint16_t)brp;
                t->ts1 = (uint8_t)ts1;
                t->ts2 = (uint8_t)ts2;
                t->sjw = (uint8_t)((ts2 < 4U) ? ts2 : 4U);
                t->sample_permille = (uint16_t)sp;
            }
        }
    }
    return (best_err == UINT32_MAX) ? HAL_ERR_ARG : HAL_OK;
}

uint32_t bxcan_btr(const bxcan_timing_t *t)
{
    return ((uint32_t)t->brp - 1U) | (((uint32_t)t->ts1 - 1U) << 16U) |
           (((uint32_t)t->ts2 - 1U) << 20U) | (((uint32_t)t->sjw - 1U) << 24U);
}
