/**
 * @file xcp.c
 * @brief XCP on CAN slave, see xcp.h: the session and memory access (xcp_init, the command
 *        dispatch with each command's least length, CONNECT and the session commands, seed &
 *        key, MTA, UPLOAD, SHORT_UPLOAD, DOWNLOAD, the calibration pages). The DAQ lists are
 *        in xcp_daq.c, the bus budget in xcp_budget.c, the access check in xcp_memory.c (what
 *        they share: xcp_internal.h).
 */
#include "xcp.h"

#include <string.h>

#include "xcp_internal.h"

#define SESSION_DAQ_RUNNING 0x40U

bool xcp_init(xcp_t *x, const xcp_config_t *cfg)
{
    bool good = (x != NULL) && (cfg != NULL);
    good = good && (cfg->event_period_us > 0U) && (cfg->bitrate > 0U) &&
           (cfg->max_load_pct >= 1U) && (cfg->max_load_pct <= 100U) &&
           ((cfg->n_objects == 0U) || (cfg->objects != NULL)) && (cfg->memory != NULL) &&
           (cfg->clock_us != NULL) &&
           ((uint64_t)cfg->base + cfg->memory_size <= ((uint64_t)1U << 32U));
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

static bool in_cal(const xcp_t *x, uint32_t addr, uint32_t len)
{
    return (x->cfg.cal_size > 0U) && (addr >= x->cfg.cal_addr) &&
           ((uint64_t)addr + len <= (uint64_t)x->cfg.cal_addr + x->cfg.cal_size);
}

/* The length of the GET_ID name: strlen's for any name shorter than 4 GiB. Not strlen itself:
 * newlib-nano's is 220 B, placed on a 64-byte boundary, for this one use; the bound also keeps
 * gcc from turning this loop back into a call of it. */
static uint32_t name_length(const char *s)
{
    uint32_t n = 0U;
    while ((n < UINT32_MAX) && (s[n] != '\0')) {
        n++;
    }
    return n;
}

/* Copy len readable bytes at addr from the page selected for XCP access; false: denied. */
static bool read_mem(xcp_t *x, uint32_t addr, uint8_t len, uint8_t *dst)
{
    bool good = xcp_inside(x, addr, len, XCP_ACCESS_READ | XCP_ACCESS_CAL);
    if (good) {
        /* byte by byte: a read may span an object next to the calibration region and the
         * region itself, whose bytes then come from the page selected for XCP access */
        for (uint32_t i = 0U; i < len; i++) {
            const uint32_t at = addr + i;
            dst[i] = ((x->xcp_page == 0U) && in_cal(x, at, 1U))
                         ? x->cfg.cal_reference[at - x->cfg.cal_addr]
                         : x->cfg.memory[at];
        }
    } else {
        x->stats.denied++;
    }
    return good;
}

static void upload(xcp_t *x, uint8_t n, xcp_reply_t *r)
{
    if ((n == 0U) || (n > (XCP_MAX_CTO - 1U))) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->mta_name) {
        const char *name = (x->cfg.name != NULL) ? x->cfg.name : "";
        const uint32_t size = name_length(name);
        if ((x->mta > size) || (n > size - x->mta)) {
            x->stats.denied++; /* past the name: refused and counted like any other access */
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

static void download(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint8_t n = d[1];
    if ((x->locked & XCP_RES_CALPAG) != 0U) {
        r->err = XCP_ERR_ACCESS_LOCKED;
    } else if ((n == 0U) || (n > (XCP_MAX_CTO - 2U))) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if (x->mta_name || !xcp_inside(x, x->mta, n, XCP_ACCESS_CAL) || !in_cal(x, x->mta, n)) {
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

static void set_cal_page(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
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

static void get_cal_page(const xcp_t *x, const uint8_t *d, xcp_reply_t *r)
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

static void get_seed(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    const uint8_t resource = d[2];
    const uint64_t now = x->cfg.clock_us(x->cfg.user);
    if ((d[1] != 0U) || !one_resource(resource)) {
        r->err = XCP_ERR_OUT_OF_RANGE;
    } else if ((x->locked & resource) == 0U) {
        r->f->data[1] = 0U; /* not protected: no seed needed */
        ok(r, 2U);
    } else if ((now < x->lockout_until_us) || !x->cfg.secret_set) {
        r->err = XCP_ERR_ACCESS_DENIED; /* a wrong key was given lately, or no secret */
    } else {
        /* "seed" | count | clock | resource under this start's entropy: new after a restart
         * too, as long as the entropy is */
        uint8_t msg[4U + 4U + 8U + 1U] = {'s', 'e', 'e', 'd'};
        xcp_put32(&msg[4], x->seeds);
        xcp_put32(&msg[8], (uint32_t)now);
        xcp_put32(&msg[12], (uint32_t)(now >> 32U));
        msg[16] = resource;
        const uint64_t h = siphash24(x->cfg.entropy, msg, sizeof msg);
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

static void disconnect(xcp_t *x)
{
    xcp_daq_stop_all(x);
    x->connected = false;
    x->seed_resource = 0U;
    x->locked = x->cfg.protect;
}

static void unlock(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    uint8_t want[XCP_KEY_LEN];
    if (x->seed_resource == 0U) {
        r->err = XCP_ERR_SEQUENCE;
    } else if (d[1] != XCP_KEY_LEN) {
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
            x->lockout_until_us =
                x->cfg.clock_us(x->cfg.user) + (uint64_t)x->cfg.lockout_ms * 1000U;
            r->err = XCP_ERR_ACCESS_LOCKED;
            disconnect(x); /* the session ends with the error */
        }
    }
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

/* The commands of a session (connected), each answering into r; d holds at least the
 * command's ASAM layout (checked by xcp_command). */
static void session_command(xcp_t *x, const uint8_t *d, xcp_reply_t *r)
{
    proto_frame_t *f = r->f;
    switch (d[0]) {
    case CMD_DISCONNECT:
        disconnect(x);
        ok(r, 1U);
        break;
    case CMD_GET_STATUS:
        f->data[1] = xcp_daq_running(x) ? SESSION_DAQ_RUNNING : 0U;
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
        const uint32_t n = (d[1] == 1U) && (x->cfg.name != NULL) ? name_length(x->cfg.name)
                                                                  : 0U;
        f->data[1] = 0U; /* mode 0: UPLOAD it from the MTA */
        f->data[2] = 0U;
        f->data[3] = 0U;
        xcp_put32(&f->data[4], n);
        x->mta = 0U;
        x->mta_name = true;
        ok(r, 8U);
        break;
    }
    case CMD_GET_SEED:
        get_seed(x, d, r);
        break;
    case CMD_UNLOCK:
        unlock(x, d, r);
        break;
    case CMD_SET_MTA:
    case CMD_SHORT_UPLOAD: /* both set the MTA; SHORT_UPLOAD then uploads from it */
        if (d[3] != 0U) {
            r->err = XCP_ERR_OUT_OF_RANGE; /* one address extension, 0 */
        } else {
            x->mta = xcp_offset(x, &d[4]);
            x->mta_name = false;
            if (d[0] == CMD_SET_MTA) {
                ok(r, 1U);
            } else {
                upload(x, d[1], r);
            }
        }
        break;
    case CMD_UPLOAD:
        upload(x, d[1], r);
        break;
    case CMD_DOWNLOAD:
        download(x, d, r);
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
        xcp_put32(&f->data[4], x->now_us);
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
    default: /* an implemented code (xcp_command checked): a DAQ list command */
        if ((x->locked & XCP_RES_DAQ) != 0U) {
            r->err = XCP_ERR_ACCESS_LOCKED;
        } else {
            xcp_daq_command(x, d, r); /* the DAQ lists: xcp_daq.c */
        }
        break;
    }
}

/* The bytes of each implemented command's ASAM layout, by code from CMD_FIRST; 0: not
 * implemented. UNLOCK and DOWNLOAD also need their n bytes (length_needed). */
#define CMD_FIRST CMD_ALLOC_ODT_ENTRY
static const uint8_t min_len[0x100U - CMD_FIRST] = {
    [CMD_CONNECT - CMD_FIRST] = 2U,
    [CMD_DISCONNECT - CMD_FIRST] = 1U,
    [CMD_GET_STATUS - CMD_FIRST] = 1U,
    [CMD_SYNCH - CMD_FIRST] = 1U,
    [CMD_GET_COMM_MODE_INFO - CMD_FIRST] = 1U,
    [CMD_GET_ID - CMD_FIRST] = 2U,
    [CMD_GET_SEED - CMD_FIRST] = 3U,
    [CMD_UNLOCK - CMD_FIRST] = 2U,
    [CMD_SET_MTA - CMD_FIRST] = 8U,
    [CMD_UPLOAD - CMD_FIRST] = 2U,
    [CMD_SHORT_UPLOAD - CMD_FIRST] = 8U,
    [CMD_DOWNLOAD - CMD_FIRST] = 2U,
    [CMD_SET_CAL_PAGE - CMD_FIRST] = 4U,
    [CMD_GET_CAL_PAGE - CMD_FIRST] = 3U,
    [CMD_SET_DAQ_PTR - CMD_FIRST] = 6U,
    [CMD_WRITE_DAQ - CMD_FIRST] = 8U,
    [CMD_SET_DAQ_LIST_MODE - CMD_FIRST] = 8U,
    [CMD_START_STOP_DAQ_LIST - CMD_FIRST] = 4U,
    [CMD_START_STOP_SYNCH - CMD_FIRST] = 2U,
    [CMD_GET_DAQ_CLOCK - CMD_FIRST] = 1U,
    [CMD_GET_DAQ_PROCESSOR_INFO - CMD_FIRST] = 1U,
    [CMD_GET_DAQ_RESOLUTION_INFO - CMD_FIRST] = 1U,
    [CMD_FREE_DAQ - CMD_FIRST] = 1U,
    [CMD_ALLOC_DAQ - CMD_FIRST] = 4U,
    [CMD_ALLOC_ODT - CMD_FIRST] = 5U,
    [CMD_ALLOC_ODT_ENTRY - CMD_FIRST] = 6U,
};

/* The bytes the command in d[0..len) needs (its ASAM layout), 0: not implemented. UNLOCK's
 * key and DOWNLOAD's data: 2 + n bytes, n (d[1]) at most the MAX_CTO - 2 one frame holds
 * (a larger n is the command's own error). */
static uint8_t length_needed(const uint8_t *d, uint8_t len)
{
    uint8_t need = (d[0] >= CMD_FIRST) ? min_len[d[0] - CMD_FIRST] : 0U;
    if (((d[0] == CMD_UNLOCK) || (d[0] == CMD_DOWNLOAD)) && (len >= 2U)) {
        need = (uint8_t)(2U + ((d[1] < XCP_MAX_CTO - 2U) ? d[1] : XCP_MAX_CTO - 2U));
    }
    return need;
}

bool xcp_command(xcp_t *x, const uint8_t data[], uint8_t len, proto_frame_t *res)
{
    bool answer = false;
    if ((len >= 1U) && (len <= XCP_MAX_CTO)) {
        const uint8_t need = length_needed(data, len);
        /* not connected: only a complete CONNECT is answered */
        answer = x->connected || ((data[0] == CMD_CONNECT) && (len >= need));
        if (answer) {
            memset(res, 0, sizeof *res);
            res->id = x->cfg.id_res;
            xcp_reply_t r = {res, XCP_OK};
            if (need == 0U) {
                r.err = XCP_ERR_CMD_UNKNOWN; /* whatever is locked */
            } else if (len < need) {
                r.err = XCP_ERR_CMD_SYNTAX; /* shorter than its layout: nothing is done */
            } else if (data[0] == CMD_CONNECT) {
                connect(x, res);
            } else {
                session_command(x, data, &r);
            }
            if (r.err != XCP_OK) {
                memset(res->data, 0, sizeof res->data);
                res->data[0] = PID_ERR;
                res->data[1] = r.err;
                res->len = 2U;
                x->stats.errors++;
            }
            x->stats.commands++;
        }
        x->load_pct = xcp_bus_load_pct(x);
    }
    return answer;
}
