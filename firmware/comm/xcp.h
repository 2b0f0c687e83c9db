/**
 * @file xcp.h
 * @brief An XCP on CAN slave (ASAM MCD-1 XCP, classic CAN): measurement, calibration with two
 *        pages, seed and key, and dynamic DAQ with one event per control period.
 *
 * Transport: classic CAN, no XCP header (byte 0 is the command or the packet id), MAX_CTO =
 * MAX_DTO = 8, Intel byte order, byte address granularity, no block modes. Commands arrive on
 * id_cmd; responses, errors and DAQ packets leave on id_res (both from the configuration).
 *
 * Commands: CONNECT, DISCONNECT, GET_STATUS, SYNCH, GET_COMM_MODE_INFO, GET_ID, GET_SEED,
 * UNLOCK, SET_MTA, UPLOAD, SHORT_UPLOAD, DOWNLOAD, SET_CAL_PAGE, GET_CAL_PAGE, GET_DAQ_CLOCK,
 * FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY, SET_DAQ_PTR, WRITE_DAQ, SET_DAQ_LIST_MODE,
 * START_STOP_DAQ_LIST, START_STOP_SYNCH, GET_DAQ_PROCESSOR_INFO, GET_DAQ_RESOLUTION_INFO.
 * Anything else is ERR_CMD_UNKNOWN; while not connected, everything but CONNECT is ignored.
 *
 * Memory: an XCP address (extension 0) is a byte offset into the configured memory (the
 * application's state). Every access, UPLOAD, SHORT_UPLOAD, DOWNLOAD and WRITE_DAQ alike,
 * must lie wholly inside the objects of the configured table (contiguous objects may be
 * spanned): any other address is ERR_ACCESS_DENIED, and nothing is read or written.
 *
 * Calibration: the calibration objects form one region [cal_addr, cal_addr + cal_size), the
 * working page (page 1, RAM); page 0 is the reference page (the values the firmware started
 * with, read-only). UPLOAD reads the page selected for XCP access. DOWNLOAD needs the working
 * page selected for XCP access and goes through the cal_write hook, which decides whether and
 * when the bytes take effect (the application validates the whole parameter set and applies
 * it between two control periods); its error code is the response. SET_CAL_PAGE of the ECU
 * page goes through the cal_page hook the same way.
 *
 * Protection: the resources in protect (CAL/PAG, DAQ) are locked at CONNECT. GET_SEED gives
 * a 6-byte seed, the first 6 bytes of SipHash-2-4(secret, "seed" | count | time | resource);
 * UNLOCK expects the first 6 bytes of SipHash-2-4(secret, "key" | seed | resource) (bytes of
 * the 64-bit value, little-endian; the counter and time little-endian). A wrong key is
 * ERR_ACCESS_LOCKED, is counted, ends the session, and GET_SEED is refused (ERR_ACCESS_DENIED)
 * for lockout_events events after it.
 *
 * DAQ: dynamic lists (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY in that order), one
 * event (0, the control period), absolute ODT numbers as packet ids, 7 data bytes per ODT.
 * A list whose mode asks for timestamps (SET_DAQ_LIST_MODE bit 0x10) carries a 4-byte
 * timestamp in microseconds in its first ODT, which then holds 3 data bytes. A list is
 * started only if the bus can carry it: the bits per second of the other traffic and of every
 * running list's packets, each counted at its worst case (a standard frame of its length with
 * the most stuffing bits: 135 bits for 8 bytes), must stay within max_load_pct of the bitrate
 * (ERR_DAQ_CONFIG otherwise).
 *
 * Work per call is bounded: a command loops over the object table once for each object its
 * byte range (at most 7 bytes) spans; an event writes at most XCP_MAX_ODT packets. Not
 * reentrant for one xcp_t: call xcp_command() and xcp_event() from one context (the
 * application's).
 *
 * This header is the slave's whole manual; three files implement it. xcp.c: xcp_init(),
 * xcp_command() (the dispatch, CONNECT and the session commands, seed & key with xcp_key(),
 * MTA, UPLOAD, SHORT_UPLOAD, DOWNLOAD, the calibration pages); xcp_daq.c: the DAQ list
 * commands and xcp_event(); xcp_budget.c: the bus budget and xcp_bus_load_pct().
 * xcp_internal.h, what they share, is not part of this interface.
 */
#ifndef XCP_H
#define XCP_H

#include <stdbool.h>
#include <stdint.h>

#include "protocol.h"
#include "siphash.h"

#define XCP_MAX_CTO 8U
#define XCP_MAX_DTO 8U
#define XCP_MAX_DAQ 4U         /**< DAQ lists */
#define XCP_MAX_ODT 16U        /**< ODTs of all lists together: the most DAQ packets an event */
#define XCP_MAX_ENTRIES 64U    /**< ODT entries of all ODTs together */
#define XCP_SEED_LEN 6U
#define XCP_KEY_LEN 6U
#define XCP_TIMESTAMP_LEN 4U
#define XCP_BITS_PER_FRAME 135U /**< 8-byte standard frame, worst-case bit stuffing */

/** Worst-case bits of a standard data frame of dlc bytes: 47 + 8 dlc, and a stuff bit for
 *  every 4 of the 34 + 8 dlc bits stuffing applies to (the most it can add). */
#define XCP_FRAME_BITS(dlc) (47U + 8U * (dlc) + (34U + 8U * (dlc) - 1U) / 4U)

/** Resources (CONNECT, GET_STATUS, GET_SEED). */
#define XCP_RES_CALPAG 0x01U
#define XCP_RES_DAQ 0x04U

/** Error codes (the second byte of an ERR packet). */
#define XCP_OK 0xFFU /**< not an error: what the hooks return on success */
#define XCP_ERR_CMD_SYNCH 0x00U
#define XCP_ERR_DAQ_ACTIVE 0x11U
#define XCP_ERR_CMD_UNKNOWN 0x20U
#define XCP_ERR_CMD_SYNTAX 0x21U
#define XCP_ERR_OUT_OF_RANGE 0x22U
#define XCP_ERR_WRITE_PROTECTED 0x23U
#define XCP_ERR_ACCESS_DENIED 0x24U
#define XCP_ERR_ACCESS_LOCKED 0x25U
#define XCP_ERR_PAGE_NOT_VALID 0x26U
#define XCP_ERR_MODE_NOT_VALID 0x27U
#define XCP_ERR_SEGMENT_NOT_VALID 0x28U
#define XCP_ERR_SEQUENCE 0x29U
#define XCP_ERR_DAQ_CONFIG 0x2AU
#define XCP_ERR_MEMORY_OVERFLOW 0x30U

/** Object access (xcp_object_t.access). */
#define XCP_ACCESS_READ 0x01U /**< a measurement: UPLOAD and DAQ */
#define XCP_ACCESS_CAL 0x02U  /**< a calibration object: also DOWNLOAD, on the pages */

/** One measurable or calibratable object: bytes [addr, addr + size) of the memory. */
typedef struct {
    uint32_t addr;
    uint32_t size;
    uint8_t access; /**< XCP_ACCESS_* */
} xcp_object_t;

/** DOWNLOAD of len bytes at addr, inside the calibration region, the working page selected
 *  for XCP access. ecu_working: the controller runs on the working page. Returns XCP_OK
 *  (written) or the XCP error code to answer (nothing written). */
typedef uint8_t (*xcp_cal_write_fn)(void *user, uint32_t addr, const uint8_t data[], uint8_t len,
                                    bool ecu_working);
/** SET_CAL_PAGE of the ECU page (0 reference, 1 working). Returns XCP_OK or the error code. */
typedef uint8_t (*xcp_cal_page_fn)(void *user, uint8_t page);

/** Everything the slave is configured with. */
typedef struct {
    uint32_t id_cmd;             /**< CAN id master -> slave (11-bit) */
    uint32_t id_res;             /**< CAN id slave -> master: responses and DAQ */
    uint8_t secret[SIPHASH_KEY_LEN]; /**< the seed & key secret */
    bool secret_set;             /**< false: no key is ever right (GET_SEED is refused) */
    uint8_t protect;             /**< XCP_RES_* locked until UNLOCK (0: none) */
    uint16_t lockout_events;     /**< events GET_SEED is refused after a wrong key */
    uint32_t event_period_us;    /**< cycle of event 0, us, > 0 */
    uint32_t bitrate;            /**< bit/s of the bus, > 0 */
    uint32_t base_bits_per_s;    /**< worst-case bits/s of the traffic that is not DAQ */
    uint8_t max_load_pct;        /**< bus load DAQ may bring the total to, 1..100 */
    const xcp_object_t *objects; /**< the access table */
    uint16_t n_objects;
    uint8_t *memory;             /**< address 0 of the XCP address space */
    uint32_t memory_size;
    uint32_t cal_addr;           /**< the calibration region (working page) */
    uint32_t cal_size;
    const uint8_t *cal_reference; /**< the reference page, cal_size bytes */
    xcp_cal_write_fn cal_write;
    xcp_cal_page_fn cal_page;
    void *user;                  /**< handed to the hooks */
    const char *name;            /**< GET_ID 1: the A2L file name without extension */
} xcp_config_t;

/** Counters; they only increase. */
typedef struct {
    uint32_t commands;     /**< commands answered */
    uint32_t errors;       /**< ERR packets sent */
    uint32_t denied;       /**< accesses outside the table refused */
    uint32_t bad_keys;     /**< wrong keys */
    uint32_t unlocks;      /**< resources unlocked */
    uint32_t cal_writes;   /**< DOWNLOADs the application accepted */
    uint32_t cal_refused;  /**< DOWNLOADs and page switches the application refused */
    uint32_t daq_packets;  /**< DAQ packets sent */
    uint32_t daq_overload; /**< DAQ packets that did not fit the output of an event */
} xcp_stats_t;

typedef struct {
    uint32_t addr;
    uint8_t size;
} xcp_entry_t;

typedef struct {
    uint8_t first;  /**< index of its first entry */
    uint8_t count;  /**< entries allocated */
    uint8_t bytes;  /**< payload bytes written */
} xcp_odt_t;

typedef struct {
    uint8_t first_odt;
    uint8_t n_odt;
    uint8_t prescaler;
    uint8_t countdown;
    bool timestamp; /**< its first ODT carries the timestamp */
    bool mode_set;  /**< SET_DAQ_LIST_MODE was given */
    bool selected;
    bool running;
} xcp_daq_t;

/** Slave state (caller-owned). */
typedef struct {
    xcp_config_t cfg;
    bool connected;
    uint8_t locked;             /**< resources currently locked */
    uint8_t seed[XCP_SEED_LEN];
    uint8_t seed_resource;      /**< resource of the seed handed out, 0: none */
    uint32_t seeds;             /**< seeds handed out (makes each one new) */
    uint32_t lockout;           /**< events left before GET_SEED is answered again */
    uint32_t mta;
    bool mta_name;              /**< MTA points into the GET_ID string, not the memory */
    uint8_t ecu_page;
    uint8_t xcp_page;
    uint32_t now_us;            /**< time of the last event */
    uint8_t alloc;              /**< where the dynamic allocation sequence stands */
    uint8_t n_daq, n_odt, n_entry;
    xcp_daq_t daq[XCP_MAX_DAQ];
    xcp_odt_t odt[XCP_MAX_ODT];
    xcp_entry_t entry[XCP_MAX_ENTRIES];
    float load_pct;             /**< xcp_bus_load_pct() after the last command */
    bool ptr_valid;
    uint8_t ptr_odt;            /**< absolute ODT of the DAQ pointer */
    uint8_t ptr_entry;          /**< entry within it */
    uint8_t ptr_daq;
    xcp_stats_t stats;
} xcp_t;

/** Configure the slave, disconnected, DAQ free, both pages 1 (working). Returns false (and
 *  leaves x) for a NULL x, cfg or memory, objects NULL with n_objects > 0, a zero period or
 *  bitrate, a load limit outside 1..100, a calibration region outside the memory, or one
 *  (cal_size > 0) without the reference page and both hooks. */
bool xcp_init(xcp_t *x, const xcp_config_t *cfg);

/** One command frame (id_cmd). Returns true with the response in *res (on id_res), false
 *  when there is nothing to answer (not connected and not CONNECT, or len not 1..8). */
bool xcp_command(xcp_t *x, const uint8_t data[], uint8_t len, proto_frame_t *res);

/** The control period's event at time_us: the DAQ packets of the running lists that are due
 *  (while connected), at most max, into out; returns how many (the rest counted in
 *  daq_overload). Also the session's clock: GET_DAQ_CLOCK and the seeds read time_us, and
 *  the lock-out after a wrong key counts these events. */
unsigned xcp_event(xcp_t *x, uint32_t time_us, proto_frame_t out[], unsigned max);

/** Bus load in percent the traffic and the running lists take, worst case (see the file
 *  comment). */
float xcp_bus_load_pct(const xcp_t *x);

/** The key UNLOCK expects for seed and resource (what a master computes). */
void xcp_key(const uint8_t secret[SIPHASH_KEY_LEN], const uint8_t seed[XCP_SEED_LEN],
             uint8_t resource, uint8_t key[XCP_KEY_LEN]);

#endif /* XCP_H */
