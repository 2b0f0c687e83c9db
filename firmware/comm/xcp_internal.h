/**
 * @file xcp_internal.h
 * @brief What the four files of the XCP slave share. NOT part of the public interface:
 *        only xcp.c, xcp_daq.c, xcp_budget.c and xcp_memory.c include it; everything else
 *        (the application, the HAL, the tests) uses xcp.h, the slave's manual, alone.
 *
 * The slave is one module in four files, whose calls run one way (xcp.c -> xcp_daq.c ->
 * xcp_budget.c, and the first two -> xcp_memory.c): xcp.c, the session and memory access
 * (xcp_init, the command dispatch, CONNECT and the session commands, seed & key, MTA, UPLOAD,
 * SHORT_UPLOAD, DOWNLOAD, the calibration pages); xcp_daq.c, the DAQ lists (their commands
 * and xcp_event, the sampling); xcp_budget.c, the bus budget (worst-case bits per ODT and
 * list, the load, whether a list fits); xcp_memory.c, the access check every read and write
 * goes through, and the byte order of packet fields. xcp_command checks a command's code and
 * length before anything else runs: every handler may read the whole ASAM layout of its
 * command from d. Inside the slave, memory positions are offsets into cfg.memory (an XCP
 * address less cfg.base, see xcp_offset). The rules of xcp.h hold here too: one context per
 * xcp_t, bounded work per call, nothing allocated.
 */
#ifndef XCP_INTERNAL_H
#define XCP_INTERNAL_H

#include <stdbool.h>
#include <stdint.h>

#include "xcp.h"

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

/* A response under construction: xcp_command() turns err into an ERR packet. */
typedef struct {
    proto_frame_t *f;
    uint8_t err; /* XCP_OK or the error to send */
} xcp_reply_t;

/* Intel byte order, from and into a frame's bytes. */
static inline uint16_t get16(const uint8_t *p)
{
    return (uint16_t)(p[0] | ((uint16_t)p[1] << 8U));
}

static inline uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8U) | ((uint32_t)p[2] << 16U) |
           ((uint32_t)p[3] << 24U);
}

static inline void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8U);
}

/* The offset into the memory of the XCP address at p (Intel): the address less base. Every
 * address outside the memory gives an offset >= memory_size (xcp_init keeps the memory below
 * 2^32: base + memory_size <= 2^32), so that xcp_inside refuses it and any range from it. */
static inline uint32_t xcp_offset(const xcp_t *x, const uint8_t *p)
{
    return get32(p) - x->cfg.base;
}

/* xcp_memory.c. Not inline: one copy serves the session and the event's timestamp (inlined into
 * xcp_event at -Os it took 26 B more flash). */
void xcp_put32(uint8_t *p, uint32_t v);

/* A positive response of len bytes (the PID and what the command wrote after it). */
static inline void ok(xcp_reply_t *r, uint8_t len)
{
    r->f->data[0] = PID_RES;
    r->f->len = len;
}

/* xcp_memory.c: are bytes [addr, addr + len) all inside objects with the given access (XCP_ACCESS_*
 * bits, any of them)? Contiguous objects may be spanned; a zero length is never inside. */
bool xcp_inside(const xcp_t *x, uint32_t addr, uint32_t len, uint8_t access);

/* xcp_daq.c: one DAQ list command (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY,
 * SET_DAQ_PTR, WRITE_DAQ, SET_DAQ_LIST_MODE, START_STOP_DAQ_LIST, START_STOP_SYNCH) of a
 * session whose DAQ resource is unlocked, answered into r; d holds at least the command's
 * ASAM layout (xcp_command checks the length first). Any other code is ERR_CMD_UNKNOWN. */
void xcp_daq_command(xcp_t *x, const uint8_t *d, xcp_reply_t *r);

/* xcp_daq.c: stop every list and clear every selection (DISCONNECT, a wrong key). */
void xcp_daq_stop_all(xcp_t *x);

/* Is any list running (GET_STATUS)? Inline: only xcp.c asks, and out of line in xcp_daq.c it
 * took 20 B more flash. */
static inline bool xcp_daq_running(const xcp_t *x)
{
    bool any = false;
    for (unsigned i = 0U; i < x->n_daq; i++) {
        any = any || x->daq[i].running;
    }
    return any;
}

/* xcp_budget.c: would the bus carry the running lists, with list extra (or -1: none) and,
 * with selected, every selected list, within max_load_pct (worst case, see xcp.h)? */
bool xcp_budget_fits(const xcp_t *x, int extra, bool selected);

#endif /* XCP_INTERNAL_H */
