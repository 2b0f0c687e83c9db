/**
 * @file xcp_daq.c
 * @brief XCP on CAN slave, see xcp.h: the dynamic DAQ lists (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT,
 *        ALLOC_ODT_ENTRY, SET_DAQ_PTR, WRITE_DAQ, SET_DAQ_LIST_MODE, START_STOP_DAQ_LIST,
 *        START_STOP_SYNCH) and xcp_event, the sampling of the running lists once a control
 *        period. xcp.c dispatches the commands here; the bus budget is xcp_budget.c's.
 */
#include "xcp.h"

#include <string.h>

#include "xcp_internal.h"

/* The dynamic allocation sequence. */
enum { ALLOC_FREE = 0, ALLOC_DAQ = 1, ALLOC_ODT = 2, ALLOC_ENTRY = 3 };

#define MODE_STIM 0x02U
#define MODE_PID_OFF 0x20U
#define MODE_TIMESTAMP 0x10U

/* Every list stopped, no selection left, see xcp_internal.h. */
void xcp_daq_stop_all(xcp_t *x)
{
    for (unsigned i = 0U; i < XCP_MAX_DAQ; i++) {
        x->daq[i].running = false;
        x->daq[i].selected = false;
    }
}

static bool daq_ready(const xcp_daq_t *q)
{
    return q->mode_set && (q->n_odt > 0U);
}

static void free_daq(xcp_t *x, xcp_reply_t *r)
{
    xcp_daq_stop_all(x);
    x->n_daq = 0U;
    x->n_odt = 0U;
    x->n_entry = 0U;
    x->ptr_valid = false;
    memset(x->daq, 0, sizeof x->daq);
    x->alloc = ALLOC_FREE;
    ok(r, 1U);
}

static void alloc_daq(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint16_t count = get16(&d[2]);
    if (x->alloc != ALLOC_FREE) {
        r->err = XCP_ERR_SEQUENCE;
    } else if (count > XCP_MAX_DAQ) {
        r->err = XCP_ERR_MEMORY_OVERFLOW;
    } else {
        x->n_daq = (uint8_t)count;
        for (unsigned i = 0U; i < count; i++) {
            x->daq[i].prescaler = 1U;
        }
        x->alloc = ALLOC_DAQ;
        ok(r, 1U);
    }
}

static void alloc_odt(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint16_t list = get16(&d[2]);
    const uint8_t count = d[4];
    if ((x->alloc != ALLOC_DAQ) && (x->alloc != ALLOC_ODT)) {
        r->err = XCP_ERR_SEQUENCE;
    } else if ((list >= x->n_daq) || (x->daq[list].n_odt != 0U)) {
        r->err = (list >= x->n_daq) ? XCP_ERR_OUT_OF_RANGE : XCP_ERR_SEQUENCE;
    } else if (count > XCP_MAX_ODT - x->n_odt) {
        r->err = XCP_ERR_MEMORY_OVERFLOW;
    } else {
        x->daq[list].first_odt = x->n_odt;
        x->daq[list].n_odt = count;
        for (unsigned i = 0U; i < count; i++) {
            x->odt[x->n_odt + i].first = x->n_entry;
            x->odt[x->n_odt + i].count = 0U;
            x->odt[x->n_odt + i].bytes = 0U;
        }
        x->n_odt = (uint8_t)(x->n_odt + count);
        x->alloc = ALLOC_ODT;
        ok(r, 1U);
    }
}

static void alloc_odt_entry(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint16_t list = get16(&d[2]);
    const uint8_t odt = d[4];
    const uint8_t count = d[5];
    if ((x->alloc != ALLOC_ODT) && (x->alloc != ALLOC_ENTRY)) {
        r->err = XCP_ERR_SEQUENCE;
    } else if ((list >= x->n_daq) || (odt >= x->daq[list].n_odt)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (count > XCP_MAX_ENTRIES - x->n_entry) {
        r->err = XCP_ERR_MEMORY_OVERFLOW;
    } else {
        xcp_odt_t *o = &x->odt[x->daq[list].first_odt + odt];
        if (o->count != 0U) {
            r->err = XCP_ERR_SEQUENCE;
        } else {
            o->first = x->n_entry;
            o->count = count;
            memset(&x->entry[o->first], 0, count * sizeof x->entry[0]);
            x->n_entry = (uint8_t)(x->n_entry + count);
            x->alloc = ALLOC_ENTRY;
            ok(r, 1U);
        }
    }
}

static void set_daq_ptr(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint16_t list = get16(&d[2]);
    const uint8_t odt = d[4];
    const uint8_t entry = d[5];
    if ((list >= x->n_daq) || (odt >= x->daq[list].n_odt) ||
        (entry >= x->odt[x->daq[list].first_odt + odt].count)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->daq[list].running) {
        r->err = XCP_ERR_DAQ_ACTIVE;
    } else {
        x->ptr_daq = (uint8_t)list;
        x->ptr_odt = (uint8_t)(x->daq[list].first_odt + odt);
        x->ptr_entry = entry;
        x->ptr_valid = true;
        ok(r, 1U);
    }
}

static void write_daq(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint8_t size = d[2];
    const uint32_t addr = xcp_offset(x, &d[4]);
    if (!x->ptr_valid || (x->ptr_entry >= x->odt[x->ptr_odt].count)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->daq[x->ptr_daq].running) {
        r->err = XCP_ERR_DAQ_ACTIVE;
    } else if ((d[1] != 0xFFU) || (d[3] != 0U) || (size == 0U)) {
        r->err = XCP_ERR_OUT_OF_RANGE; /* no bit offsets, one address extension */
    } else {
        xcp_odt_t *o = &x->odt[x->ptr_odt];
        xcp_entry_t *e = &x->entry[o->first + x->ptr_entry];
        const xcp_daq_t *q = &x->daq[x->ptr_daq];
        const uint8_t bytes = (uint8_t)(o->bytes - e->size);
        /* the PID, and the timestamp in a timestamped list's first ODT, take their room */
        const unsigned room = ((x->ptr_odt == q->first_odt) && q->timestamp)
                                  ? XCP_MAX_DTO - 1U - XCP_TIMESTAMP_LEN
                                  : XCP_MAX_DTO - 1U;
        if ((unsigned)bytes + size > room) {
            r->err = XCP_ERR_DAQ_CONFIG;
        } else if (!xcp_inside(x, addr, size, XCP_ACCESS_READ | XCP_ACCESS_CAL)) {
            x->stats.denied++;
            r->err = XCP_ERR_ACCESS_DENIED;
        } else {
            e->addr = addr;
            e->size = size;
            o->bytes = (uint8_t)(bytes + size);
            x->ptr_entry++;
            ok(r, 1U);
        }
    }
}

static void set_daq_list_mode(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint8_t mode = d[1];
    const uint16_t list = get16(&d[2]);
    if (list >= x->n_daq) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->daq[list].running) {
        r->err = XCP_ERR_DAQ_ACTIVE;
    } else if (((mode & (MODE_STIM | MODE_PID_OFF)) != 0U) || (get16(&d[4]) != 0U) ||
               (d[6] == 0U)) {
        r->err = XCP_ERR_OUT_OF_RANGE; /* DAQ only, with ids, event 0, prescaler >= 1 */
    } else if (((mode & MODE_TIMESTAMP) != 0U) && (x->daq[list].n_odt > 0U) &&
               (x->odt[x->daq[list].first_odt].bytes >
                (XCP_MAX_DTO - 1U - XCP_TIMESTAMP_LEN))) {
        r->err = XCP_ERR_DAQ_CONFIG; /* the timestamp leaves 3 bytes in the first ODT */
    } else {
        x->daq[list].timestamp = ((mode & MODE_TIMESTAMP) != 0U);
        x->daq[list].prescaler = d[6];
        x->daq[list].countdown = 0U;
        x->daq[list].mode_set = true;
        ok(r, 1U);
    }
}

static void start_stop_daq_list(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint8_t mode = d[1];
    const uint16_t list = get16(&d[2]);
    if ((list >= x->n_daq) || (mode > 2U)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else {
        xcp_daq_t *q = &x->daq[list];
        if ((mode != 0U) && !daq_ready(q)) {
            r->err = XCP_ERR_DAQ_CONFIG;
        } else if ((mode == 1U) && !q->running && !xcp_budget_fits(x, (int)list, false)) {
            r->err = XCP_ERR_DAQ_CONFIG; /* the bus could not carry it */
        } else {
            if (mode == 0U) {
                q->running = false;
            } else if (mode == 1U) {
                q->running = true;
                q->countdown = 0U;
            } else {
                q->selected = true;
            }
            r->f->data[1] = q->first_odt; /* FIRST_PID: absolute ODT numbers */
            ok(r, 2U);
        }
    }
}

static void start_stop_synch(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint8_t mode = d[1];
    if (mode == 0U) {
        xcp_daq_stop_all(x);
        ok(r, 1U);
    } else if (mode == 1U) {
        /* every selected list together must fit, with the running ones */
        bool any = false;
        for (unsigned i = 0U; i < x->n_daq; i++) {
            any = any || x->daq[i].selected;
        }
        if (!any) {
            r->err = XCP_ERR_DAQ_CONFIG;
        } else if (!xcp_budget_fits(x, -1, true)) {
            r->err = XCP_ERR_DAQ_CONFIG; /* the bus could not carry them */
        } else {
            for (unsigned i = 0U; i < x->n_daq; i++) {
                if (x->daq[i].selected) {
                    x->daq[i].running = true;
                    x->daq[i].selected = false;
                    x->daq[i].countdown = 0U;
                }
            }
            ok(r, 1U);
        }
    } else if (mode == 2U) {
        for (unsigned i = 0U; i < x->n_daq; i++) {
            if (x->daq[i].selected) {
                x->daq[i].running = false;
                x->daq[i].selected = false;
            }
        }
        ok(r, 1U);
    } else {
        r->err = XCP_ERR_MODE_NOT_VALID;
    }
}

/* The DAQ list commands, see xcp_internal.h. */
void xcp_daq_command(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    switch (d[0]) {
    case CMD_FREE_DAQ:
        free_daq(x, r);
        break;
    case CMD_ALLOC_DAQ:
        alloc_daq(x, d, r);
        break;
    case CMD_ALLOC_ODT:
        alloc_odt(x, d, r);
        break;
    case CMD_ALLOC_ODT_ENTRY:
        alloc_odt_entry(x, d, r);
        break;
    case CMD_SET_DAQ_PTR:
        set_daq_ptr(x, d, r);
        break;
    case CMD_WRITE_DAQ:
        write_daq(x, d, r);
        break;
    case CMD_SET_DAQ_LIST_MODE:
        set_daq_list_mode(x, d, r);
        break;
    case CMD_START_STOP_DAQ_LIST:
        start_stop_daq_list(x, d, r);
        break;
    case CMD_START_STOP_SYNCH:
        start_stop_synch(x, d, r);
        break;
    default:
        r->err = XCP_ERR_CMD_UNKNOWN;
        break;
    }
}

unsigned xcp_event(xcp_t *x, uint32_t time_us, proto_frame_t out[], unsigned max)
{
    unsigned n = 0U;
    x->now_us = time_us; /* what GET_DAQ_CLOCK answers */
    for (unsigned i = 0U; x->connected && (i < x->n_daq); i++) {
        xcp_daq_t *q = &x->daq[i];
        if (!q->running) {
            continue;
        }
        if (q->countdown > 0U) {
            q->countdown--;
            continue;
        }
        q->countdown = (uint8_t)(q->prescaler - 1U);
        for (unsigned j = 0U; j < q->n_odt; j++) {
            const unsigned k = q->first_odt + j;
            const xcp_odt_t *o = &x->odt[k];
            if (n >= max) {
                x->stats.daq_overload++;
                continue;
            }
            proto_frame_t *f = &out[n++];
            memset(f, 0, sizeof *f);
            f->id = x->cfg.id_res;
            f->data[0] = (uint8_t)k;
            uint8_t pos = 1U;
            if ((j == 0U) && q->timestamp) {
                xcp_put32(&f->data[1], time_us);
                pos = (uint8_t)(pos + XCP_TIMESTAMP_LEN);
            }
            for (unsigned e = 0U; e < o->count; e++) {
                const xcp_entry_t *en = &x->entry[o->first + e];
                /* checked by WRITE_DAQ and SET_DAQ_LIST_MODE: inside the table and the ODT;
                 * checked again here, so that no packet ever outgrows its frame */
                if (en->size <= XCP_MAX_DTO - pos) {
                    memcpy(&f->data[pos], &x->cfg.memory[en->addr], en->size);
                    pos = (uint8_t)(pos + en->size);
                }
            }
            f->len = pos;
            x->stats.daq_packets++;
        }
    }
    return n;
}
