/** @file xcp.c @brief XCP on CAN slave, see xcp.h. */
#include "xcp.h"

#include <string.h>

/* Command codes (ASAM XCP). */
#define CMD_CONNECT 0xFFU
#define CMD_DISCONNECT 0xFEU
#define CMD_GET_STATUS 0xFDU
#define CMD_SYNCH 0xFCU
#define CMD_GET_COMM_MODE_INFO 0xFBU
#define CMD_GET_ID 0xFAU
#define CMD_GET_SEED 0xF8U
#define CMD_UNLOCK 0xF7U
#define CMD_SET_MTA 0xF6U
#define CMD_UPLOAD 0xF5U
#define CMD_SHORT_UPLOAD 0xF4U
#define CMD_DOWNLOAD 0xF0U
#define CMD_SET_CAL_PAGE 0xEBU
#define CMD_GET_CAL_PAGE 0xEAU
#define CMD_SET_DAQ_PTR 0xE2U
#define CMD_WRITE_DAQ 0xE1U
#define CMD_SET_DAQ_LIST_MODE 0xE0U
#define CMD_START_STOP_DAQ_LIST 0xDEU
#define CMD_START_STOP_SYNCH 0xDDU
#define CMD_GET_DAQ_CLOCK 0xDCU
#define CMD_GET_DAQ_PROCESSOR_INFO 0xDAU
#define CMD_GET_DAQ_RESOLUTION_INFO 0xD9U
#define CMD_FREE_DAQ 0xD6U
#define CMD_ALLOC_DAQ 0xD5U
#define CMD_ALLOC_ODT 0xD4U
#define CMD_ALLOC_ODT_ENTRY 0xD3U

#define PID_RES 0xFFU
#define PID_ERR 0xFEU

/* The dynamic allocation sequence. */
enum { ALLOC_FREE = 0, ALLOC_DAQ = 1, ALLOC_ODT = 2, ALLOC_ENTRY = 3 };

#define SESSION_DAQ_RUNNING 0x40U
#define MODE_STIM 0x02U
#define MODE_PID_OFF 0x20U
#define MODE_TIMESTAMP 0x10U

/* A response under construction. */
typedef struct {
    proto_frame_t *f;
    uint8_t err; /* XCP_OK or the error to send */
} reply_t;

static uint16_t get16(const uint8_t *p)
{
    return (uint16_t)(p[0] | ((uint16_t)p[1] << 8U));
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8U) | ((uint32_t)p[2] << 16U) |
           ((uint32_t)p[3] << 24U);
}

static void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8U);
}

static void put32(uint8_t *p, uint32_t v)
{
    for (unsigned i = 0U; i < 4U; i++) {
        p[i] = (uint8_t)(v >> (8U * i));
    }
}

static void ok(reply_t *r, uint8_t len)
{
    r->f->data[0] = PID_RES;
    r->f->len = len;
}

bool xcp_init(xcp_t *x, const xcp_config_t *cfg)
{
    bool good = (x != NULL) && (cfg != NULL);
    good = good && (cfg->event_period_us > 0U) && (cfg->bitrate > 0U) &&
           (cfg->max_load_pct >= 1U) && (cfg->max_load_pct <= 100U) &&
           ((cfg->n_objects == 0U) || (cfg->objects != NULL)) && (cfg->memory != NULL);
    good = good && (cfg->cal_addr <= cfg->memory_size) &&
           (cfg->cal_size <= cfg->memory_size - cfg->cal_addr) &&
           ((cfg->cal_size == 0U) || ((cfg->cal_reference != NULL) && (cfg->cal_write != NULL) &&
                                      (cfg->cal_page != NULL)));
    if (good) {
        memset(x, 0, sizeof *x);
        x->cfg = *cfg;
        x->ecu_page = 1U;
        x->xcp_page = 1U;
    }
    return good;
}

/* Are bytes [addr, addr + len) all inside objects with the given access? Contiguous objects
 * may be spanned; a zero length is never inside. */
static bool inside(const xcp_t *x, uint32_t addr, uint32_t len, uint8_t access)
{
    uint32_t pos = addr;
    const uint64_t end = (uint64_t)addr + len;
    bool found = (len > 0U);
    while (found && ((uint64_t)pos < end)) {
        found = false;
        for (uint16_t i = 0U; (i < x->cfg.n_objects) && !found; i++) {
            const xcp_object_t *o = &x->cfg.objects[i];
            const uint64_t o_end = (uint64_t)o->addr + o->size;
            if (((o->access & access) != 0U) && (pos >= o->addr) && ((uint64_t)pos < o_end) &&
                (o_end <= x->cfg.memory_size)) {
                found = true;
                pos = (o_end >= end) ? (uint32_t)end : (uint32_t)o_end;
            }
        }
    }
    return found && ((uint64_t)pos >= end);
}

static bool in_cal(const xcp_t *x, uint32_t addr, uint32_t len)
{
    return (x->cfg.cal_size > 0U) && (addr >= x->cfg.cal_addr) &&
           ((uint64_t)addr + len <= (uint64_t)x->cfg.cal_addr + x->cfg.cal_size);
}

/* Copy len readable bytes at addr from the page selected for XCP access; false: denied. */
static bool read_mem(xcp_t *x, uint32_t addr, uint8_t len, uint8_t *dst)
{
    bool good = inside(x, addr, len, XCP_ACCESS_READ | XCP_ACCESS_CAL);
    if (good) {
        if ((x->xcp_page == 0U) && in_cal(x, addr, len)) {
            memcpy(dst, &x->cfg.cal_reference[addr - x->cfg.cal_addr], len);
        } else {
            memcpy(dst, &x->cfg.memory[addr], len);
        }
    } else {
        x->stats.denied++;
    }
    return good;
}

static void upload(xcp_t *x, uint8_t n, reply_t *r)
{
    if ((n == 0U) || (n > (XCP_MAX_CTO - 1U))) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->mta_name) {
        const char *name = (x->cfg.name != NULL) ? x->cfg.name : "";
        const uint32_t size = (uint32_t)strlen(name);
        if ((x->mta > size) || (n > size - x->mta)) {
            r->err = XCP_ERR_ACCESS_DENIED;
        } else {
            memcpy(&r->f->data[1], &name[x->mta], n);
            x->mta += n;
            ok(r, (uint8_t)(1U + n));
        }
    } else if (read_mem(x, x->mta, n, &r->f->data[1])) {
        x->mta += n;
        ok(r, (uint8_t)(1U + n));
    } else {
        r->err = XCP_ERR_ACCESS_DENIED;
    }
}

static void download(xcp_t *x, const uint8_t *d, uint8_t len, reply_t *r)
{
    const uint8_t n = d[1];
    if ((x->locked & XCP_RES_CALPAG) != 0U) {
        r->err = XCP_ERR_ACCESS_LOCKED;
    } else if ((n == 0U) || (n > (XCP_MAX_CTO - 2U)) || (len < (uint8_t)(2U + n))) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->mta_name || !inside(x, x->mta, n, XCP_ACCESS_CAL) || !in_cal(x, x->mta, n)) {
        x->stats.denied++;
        r->err = XCP_ERR_ACCESS_DENIED;
    } else if (x->xcp_page != 1U) {
        r->err = XCP_ERR_WRITE_PROTECTED;
    } else {
        r->err = x->cfg.cal_write(x->cfg.user, x->mta, &d[2], n, x->ecu_page == 1U);
        if (r->err == XCP_OK) {
            x->stats.cal_writes++;
            x->mta += n;
            ok(r, 1U);
        } else {
            x->stats.cal_refused++;
        }
    }
}

static void set_cal_page(xcp_t *x, const uint8_t *d, reply_t *r)
{
    const uint8_t mode = d[1];
    const uint8_t page = d[3];
    if ((x->locked & XCP_RES_CALPAG) != 0U) {
        r->err = XCP_ERR_ACCESS_LOCKED;
    } else if ((d[2] != 0U) && ((mode & 0x80U) == 0U)) {
        r->err = XCP_ERR_SEGMENT_NOT_VALID;
    } else if ((mode & 0x03U) == 0U) {
        r->err = XCP_ERR_MODE_NOT_VALID;
    } else if (page > 1U) {
        r->err = XCP_ERR_PAGE_NOT_VALID;
    } else {
        if ((mode & 0x01U) != 0U) {
            r->err = (page == x->ecu_page) ? XCP_OK : x->cfg.cal_page(x->cfg.user, page);
        }
        if (r->err == XCP_OK) {
            if ((mode & 0x01U) != 0U) {
                x->ecu_page = page;
            }
            if ((mode & 0x02U) != 0U) {
                x->xcp_page = page;
            }
            ok(r, 1U);
        } else {
            x->stats.cal_refused++;
        }
    }
}

static void get_cal_page(const xcp_t *x, const uint8_t *d, reply_t *r)
{
    if (d[2] != 0U) {
        r->err = XCP_ERR_SEGMENT_NOT_VALID;
    } else if ((d[1] != 0x01U) && (d[1] != 0x02U)) {
        r->err = XCP_ERR_MODE_NOT_VALID;
    } else {
        r->f->data[1] = 0U;
        r->f->data[2] = 0U;
        r->f->data[3] = (d[1] == 0x01U) ? x->ecu_page : x->xcp_page;
        ok(r, 4U);
    }
}

void xcp_key(const uint8_t secret[SIPHASH_KEY_LEN], const uint8_t seed[XCP_SEED_LEN],
             uint8_t resource, uint8_t key[XCP_KEY_LEN])
{
    uint8_t msg[3U + XCP_SEED_LEN + 1U] = {'k', 'e', 'y'};
    memcpy(&msg[3], seed, XCP_SEED_LEN);
    msg[3U + XCP_SEED_LEN] = resource;
    const uint64_t h = siphash24(secret, msg, sizeof msg);
    for (unsigned i = 0U; i < XCP_KEY_LEN; i++) {
        key[i] = (uint8_t)(h >> (8U * i));
    }
}

static bool one_resource(uint8_t r)
{
    return (r == XCP_RES_CALPAG) || (r == XCP_RES_DAQ);
}

static void get_seed(xcp_t *x, const uint8_t *d, reply_t *r)
{
    const uint8_t resource = d[2];
    if ((d[1] != 0U) || !one_resource(resource)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if ((x->locked & resource) == 0U) {
        r->f->data[1] = 0U; /* not protected: no seed needed */
        ok(r, 2U);
    } else if ((x->lockout > 0U) || !x->cfg.secret_set) {
        r->err = XCP_ERR_ACCESS_DENIED; /* a wrong key was given lately, or no secret */
    } else {
        uint8_t msg[4U + 4U + 4U + 1U] = {'s', 'e', 'e', 'd'};
        put32(&msg[4], x->seeds);
        put32(&msg[8], x->now_us);
        msg[12] = resource;
        const uint64_t h = siphash24(x->cfg.secret, msg, sizeof msg);
        x->seeds++;
        for (unsigned i = 0U; i < XCP_SEED_LEN; i++) {
            x->seed[i] = (uint8_t)(h >> (8U * i));
        }
        x->seed_resource = resource;
        r->f->data[1] = (uint8_t)XCP_SEED_LEN;
        memcpy(&r->f->data[2], x->seed, XCP_SEED_LEN);
        ok(r, (uint8_t)(2U + XCP_SEED_LEN));
    }
}

static void stop_all_daq(xcp_t *x)
{
    for (unsigned i = 0U; i < XCP_MAX_DAQ; i++) {
        x->daq[i].running = false;
        x->daq[i].selected = false;
    }
}

static void disconnect(xcp_t *x)
{
    stop_all_daq(x);
    x->connected = false;
    x->seed_resource = 0U;
    x->locked = x->cfg.protect;
}

static void unlock(xcp_t *x, const uint8_t *d, uint8_t len, reply_t *r)
{
    uint8_t want[XCP_KEY_LEN];
    if (x->seed_resource == 0U) {
        r->err = XCP_ERR_SEQUENCE;
    } else if ((d[1] != XCP_KEY_LEN) || (len < (uint8_t)(2U + XCP_KEY_LEN))) {
        r->err = XCP_ERR_OUT_OF_RANGE;
        x->seed_resource = 0U;
    } else {
        xcp_key(x->cfg.secret, x->seed, x->seed_resource, want);
        uint8_t diff = 0U; /* compare every byte: the time does not tell where it differs */
        for (unsigned i = 0U; i < XCP_KEY_LEN; i++) {
            diff |= (uint8_t)(want[i] ^ d[2U + i]);
        }
        if (diff == 0U) {
            x->locked &= (uint8_t)~x->seed_resource;
            x->stats.unlocks++;
            x->seed_resource = 0U;
            r->f->data[1] = x->locked;
            ok(r, 2U);
        } else {
            x->stats.bad_keys++;
            x->lockout = x->cfg.lockout_events;
            r->err = XCP_ERR_ACCESS_LOCKED;
            disconnect(x); /* the session ends with the error */
        }
    }
}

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

static bool fits(const xcp_t *x, int extra, bool selected)
{
    return load_pct(x, daq_bits_per_s(x, extra, selected)) <= (float)x->cfg.max_load_pct;
}

static bool daq_ready(const xcp_daq_t *q)
{
    return q->mode_set && (q->n_odt > 0U);
}

static void free_daq(xcp_t *x, reply_t *r)
{
    stop_all_daq(x);
    x->n_daq = 0U;
    x->n_odt = 0U;
    x->n_entry = 0U;
    x->ptr_valid = false;
    memset(x->daq, 0, sizeof x->daq);
    x->alloc = ALLOC_FREE;
    ok(r, 1U);
}

static void alloc_daq(xcp_t *x, const uint8_t *d, reply_t *r)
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

static void alloc_odt(xcp_t *x, const uint8_t *d, reply_t *r)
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

static void alloc_odt_entry(xcp_t *x, const uint8_t *d, reply_t *r)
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

static void set_daq_ptr(xcp_t *x, const uint8_t *d, reply_t *r)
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

static void write_daq(xcp_t *x, const uint8_t *d, reply_t *r)
{
    const uint8_t size = d[2];
    const uint32_t addr = get32(&d[4]);
    if (!x->ptr_valid || (x->ptr_entry >= x->odt[x->ptr_odt].count)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->daq[x->ptr_daq].running) {
        r->err = XCP_ERR_DAQ_ACTIVE;
    } else if ((d[1] != 0xFFU) || (d[3] != 0U) || (size == 0U)) {
        r->err = XCP_ERR_OUT_OF_RANGE; /* no bit offsets, one address extension */
    } else {
        xcp_odt_t *o = &x->odt[x->ptr_odt];
        xcp_entry_t *e = &x->entry[o->first + x->ptr_entry];
        const uint8_t bytes = (uint8_t)(o->bytes - e->size);
        if ((unsigned)bytes + size > (XCP_MAX_DTO - 1U)) {
            r->err = XCP_ERR_DAQ_CONFIG;
        } else if (!inside(x, addr, size, XCP_ACCESS_READ | XCP_ACCESS_CAL)) {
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

static void set_daq_list_mode(xcp_t *x, const uint8_t *d, uint8_t len, reply_t *r)
{
    const uint8_t mode = d[1];
    const uint16_t list = get16(&d[2]);
    if (len < 8U) {
        r->err = XCP_ERR_CMD_SYNTAX;
    } else if (list >= x->n_daq) {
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

static void start_stop_daq_list(xcp_t *x, const uint8_t *d, reply_t *r)
{
    const uint8_t mode = d[1];
    const uint16_t list = get16(&d[2]);
    if ((list >= x->n_daq) || (mode > 2U)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else {
        xcp_daq_t *q = &x->daq[list];
        if ((mode != 0U) && !daq_ready(q)) {
            r->err = XCP_ERR_DAQ_CONFIG;
        } else if ((mode == 1U) && !q->running && !fits(x, (int)list, false)) {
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

static void start_stop_synch(xcp_t *x, const uint8_t *d, reply_t *r)
{
    const uint8_t mode = d[1];
    if (mode == 0U) {
        stop_all_daq(x);
        ok(r, 1U);
    } else if (mode == 1U) {
        /* every selected list together must fit, with the running ones */
        bool any = false;
        for (unsigned i = 0U; i < x->n_daq; i++) {
            any = any || x->daq[i].selected;
        }
        if (!any) {
            r->err = XCP_ERR_DAQ_CONFIG;
        } else if (!fits(x, -1, true)) {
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

static bool daq_running(const xcp_t *x)
{
    bool any = false;
    for (unsigned i = 0U; i < x->n_daq; i++) {
        any = any || x->daq[i].running;
    }
    return any;
}

static void connect(xcp_t *x, proto_frame_t *f)
{
    if (!x->connected) {
        x->connected = true;
        x->locked = x->cfg.protect;
        x->seed_resource = 0U;
    }
    f->data[0] = PID_RES;
    f->data[1] = XCP_RES_CALPAG | XCP_RES_DAQ;
    f->data[2] = 0x80U; /* GET_COMM_MODE_INFO available; Intel, bytes, no block mode */
    f->data[3] = (uint8_t)XCP_MAX_CTO;
    put16(&f->data[4], (uint16_t)XCP_MAX_DTO);
    f->data[6] = 1U; /* protocol layer version */
    f->data[7] = 1U; /* transport layer version */
    f->len = 8U;
}

/* The commands of a session (connected), each answering into r. */
static void session_command(xcp_t *x, const uint8_t *d, uint8_t len, reply_t *r)
{
    proto_frame_t *f = r->f;
    switch (d[0]) {
    case CMD_DISCONNECT:
        disconnect(x);
        ok(r, 1U);
        break;
    case CMD_GET_STATUS:
        f->data[1] = daq_running(x) ? SESSION_DAQ_RUNNING : 0U;
        f->data[2] = x->locked;
        f->data[3] = 0U;
        put16(&f->data[4], 0U);
        ok(r, 6U);
        break;
    case CMD_SYNCH:
        r->err = XCP_ERR_CMD_SYNCH; /* SYNCH is answered with this error, by definition */
        break;
    case CMD_GET_COMM_MODE_INFO:
        memset(&f->data[1], 0, 7U);
        f->data[7] = 0x10U; /* driver version 1.0 */
        ok(r, 8U);
        break;
    case CMD_GET_ID: {
        const uint32_t n = (d[1] == 1U) && (x->cfg.name != NULL) ? (uint32_t)strlen(x->cfg.name)
                                                                  : 0U;
        f->data[1] = 0U; /* mode 0: UPLOAD it from the MTA */
        f->data[2] = 0U;
        f->data[3] = 0U;
        put32(&f->data[4], n);
        x->mta = 0U;
        x->mta_name = true;
        ok(r, 8U);
        break;
    }
    case CMD_GET_SEED:
        get_seed(x, d, r);
        break;
    case CMD_UNLOCK:
        unlock(x, d, len, r);
        break;
    case CMD_SET_MTA:
        if (d[3] != 0U) {
            r->err = XCP_ERR_OUT_OF_RANGE; /* one address extension, 0 */
        } else {
            x->mta = get32(&d[4]);
            x->mta_name = false;
            ok(r, 1U);
        }
        break;
    case CMD_UPLOAD:
        upload(x, d[1], r);
        break;
    case CMD_SHORT_UPLOAD:
        if (d[3] != 0U) {
            r->err = XCP_ERR_OUT_OF_RANGE;
        } else {
            x->mta = get32(&d[4]);
            x->mta_name = false;
            upload(x, d[1], r);
        }
        break;
    case CMD_DOWNLOAD:
        download(x, d, len, r);
        break;
    case CMD_SET_CAL_PAGE:
        set_cal_page(x, d, r);
        break;
    case CMD_GET_CAL_PAGE:
        get_cal_page(x, d, r);
        break;
    case CMD_GET_DAQ_CLOCK:
        f->data[1] = 0U;
        f->data[2] = 0U;
        f->data[3] = 0U;
        put32(&f->data[4], x->now_us);
        ok(r, 8U);
        break;
    case CMD_GET_DAQ_PROCESSOR_INFO:
        f->data[1] = 0x13U; /* dynamic, prescaler, timestamps */
        put16(&f->data[2], (uint16_t)XCP_MAX_DAQ);
        put16(&f->data[4], 1U); /* one event: the control period */
        f->data[6] = 0U;        /* MIN_DAQ */
        f->data[7] = 0U;        /* absolute ODT numbers, any extension, default optimisation */
        ok(r, 8U);
        break;
    case CMD_GET_DAQ_RESOLUTION_INFO:
        f->data[1] = 1U;
        f->data[2] = (uint8_t)(XCP_MAX_DTO - 1U);
        f->data[3] = 1U;
        f->data[4] = 0U;
        f->data[5] = 0x34U; /* 1 us units, per list (not fixed), 4 bytes */
        put16(&f->data[6], 1U);
        ok(r, 8U);
        break;
    default:
        if ((x->locked & XCP_RES_DAQ) != 0U) {
            r->err = ((d[0] >= CMD_ALLOC_ODT_ENTRY) && (d[0] <= CMD_SET_DAQ_PTR))
                         ? XCP_ERR_ACCESS_LOCKED
                         : XCP_ERR_CMD_UNKNOWN;
            break;
        }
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
            set_daq_list_mode(x, d, len, r);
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
        break;
    }
}

bool xcp_command(xcp_t *x, const uint8_t data[], uint8_t len, proto_frame_t *res)
{
    bool answer = false;
    if ((len >= 1U) && (len <= XCP_MAX_CTO)) {
        uint8_t d[XCP_MAX_CTO] = {0U}; /* short commands read as zero-padded */
        memcpy(d, data, len);
        memset(res, 0, sizeof *res);
        res->id = x->cfg.id_res;
        reply_t r = {res, XCP_OK};
        if (d[0] == CMD_CONNECT) {
            connect(x, res);
            answer = true;
        } else if (x->connected) {
            session_command(x, d, len, &r);
            answer = true;
        } else {
            /* not connected: only CONNECT is answered */
        }
        if (answer && (r.err != XCP_OK)) {
            memset(res->data, 0, sizeof res->data);
            res->data[0] = PID_ERR;
            res->data[1] = r.err;
            res->len = 2U;
            x->stats.errors++;
        }
        x->stats.commands += answer ? 1U : 0U;
        x->load_pct = xcp_bus_load_pct(x);
    }
    return answer;
}

unsigned xcp_event(xcp_t *x, uint32_t time_us, proto_frame_t out[], unsigned max)
{
    unsigned n = 0U;
    x->now_us = time_us;
    x->lockout -= (x->lockout > 0U) ? 1U : 0U;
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
                put32(&f->data[1], time_us);
                pos = (uint8_t)(pos + XCP_TIMESTAMP_LEN);
            }
            for (unsigned e = 0U; e < o->count; e++) {
                const xcp_entry_t *en = &x->entry[o->first + e];
                if (en->size > 0U) { /* checked by WRITE_DAQ: inside the table and the ODT */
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
