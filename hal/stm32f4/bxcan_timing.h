/**
 * @file bxcan_timing.h
 * @brief bxCAN bit timing: the prescaler and segments that give a bit rate exactly from the
 *        APB1 clock, with the sample point nearest 87.5 % (CiA 301's recommendation).
 *        Pure C99 (tested on the host).
 *
 * A bit is 1 (sync) + ts1 + ts2 time quanta of brp / pclk1 each; the bxCAN allows
 * brp 1..1024, ts1 1..16, ts2 1..8, sjw 1..4, and this picks 8..25 quanta per bit.
 * Examples: 42 MHz: 500 kbit/s = brp 6, 1 + 11 + 2 (85.7 %); 1 Mbit/s = brp 3, same segments.
 * 16 MHz (HSI): 500 kbit/s = brp 2, 1 + 13 + 2 (87.5 %).
 */
#ifndef BXCAN_TIMING_H
#define BXCAN_TIMING_H

#include <stdint.h>

#include "hal_status.h"

typedef struct {
    uint16_t brp;            /**< prescaler, 1..1024 */
    uint8_t ts1;             /**< segment 1 (propagation + phase 1), quanta, 1..16 */
    uint8_t ts2;             /**< phase segment 2, quanta, 1..8 */
    uint8_t sjw;             /**< resynchronisation jump width, quanta, 1..4 (= min(ts2, 4)) */
    uint16_t sample_permille; /**< sample point, per mille of the bit */
} bxcan_timing_t;

/**
 * Find the timing for bitrate_bps from pclk1_hz.
 * @return HAL_OK, or HAL_ERR_ARG when no prescaler divides the clock exactly into 8..25
 *         quanta per bit (or an argument is 0)
 */
hal_status_t bxcan_timing(uint32_t pclk1_hz, uint32_t bitrate_bps, bxcan_timing_t *t);

/** The CAN_BTR register value for t (normal mode: no loop-back, not silent). */
uint32_t bxcan_btr(const bxcan_timing_t *t);

#endif /* BXCAN_TIMING_H */
