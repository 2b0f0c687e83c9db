/**
 * @file xcp_budget.c
 * @brief XCP on CAN slave, see xcp.h: the bus budget. The worst-case bits of each ODT's
 *        packet (XCP_FRAME_BITS of its length) and of each list per second, the load they
 *        bring the bus to with the other traffic, whether a list about to start fits within
 *        max_load_pct, and xcp_bus_load_pct().
 */
#include "xcp.h"

#include "xcp_internal.h"

/* Bytes of the DAQ packet of an ODT: the id, the timestamp in a list's first, the data. */
static uint8_t odt_dlc(const xcp_t *x, const xcp_daq_t *q, unsigned j)
{
    const uint8_t ts = ((j == 0U) && q->timestamp) ? (uint8_t)XCP_TIMESTAMP_LEN : 0U;
    return (uint8_t)(1U + ts + x->odt[q->first_odt + j].bytes);
}

/* Worst-case bits per second of the running lists, with the one about to start (extra, or
 * -1) and, with selected, the selected ones. */
static float daq_bits_per_s(const xcp_t *x, int extra, bool selected)
{
    float bits = 0.0f;
    for (unsigned i = 0U; i < x->n_daq; i++) {
        const xcp_daq_t *q = &x->daq[i];
        if (q->running || ((int)i == extra) || (selected && q->selected)) {
            uint32_t per_event = 0U;
            for (unsigned j = 0U; j < q->n_odt; j++) {
                per_event += XCP_FRAME_BITS((uint32_t)odt_dlc(x, q, j));
            }
            bits += (float)per_event / (float)q->prescaler;
        }
    }
    return bits * (1.0e6f / (float)x->cfg.event_period_us);
}

static float load_pct(const xcp_t *x, float daq_bits)
{
    return 100.0f * ((float)x->cfg.base_bits_per_s + daq_bits) / (float)x->cfg.bitrate;
}

float xcp_bus_load_pct(const xcp_t *x)
{
    return load_pct(x, daq_bits_per_s(x, -1, false));
}

/* Would the lists fit the bus? See xcp_internal.h. */
bool xcp_budget_fits(const xcp_t *x, int extra, bool selected)
{
    return load_pct(x, daq_bits_per_s(x, extra, selected)) <= (float)x->cfg.max_load_pct;
}
