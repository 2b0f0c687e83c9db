/**
 * @file xcp.h
 * @brief An XCP on CAN slave (ASAM MCD-1 XCP, classic CAN): measurement, calibration with two
 *        pages, seed and key, and dynamic DAQ with one event per control period.
 *
 * Transport: classic CAN, no XCP header (byte 0 is the command or the packet id), MAX_CTO =
 * MAX_DTO = 8, Intel byte order, byte address granularity, no block modes. Commands arrive on
 * id_cmd; responses, errors and DAQ packets leave on id_res (both from the configuration).
 *
 * Commands, each with the bytes of its ASAM layout (the code included), the least a frame of
 * it must hold: CONNECT 2, DISCONNECT 1, GET_STATUS 1, SYNCH 1, GET_COMM_MODE_INFO 1,
 * GET_ID 2, GET_SEED 3, UNLOCK 2 + n, SET_MTA 8, UPLOAD 2, SHORT_UPLOAD 8, DOWNLOAD 2 + n,
 * SET_CAL_PAGE 4, GET_CAL_PAGE 3, GET_DAQ_CLOCK 1, GET_DAQ_PROCESSOR_INFO 1,
 * GET_DAQ_RESOLUTION_INFO 1, FREE_DAQ 1, ALLOC_DAQ 4, ALLOC_ODT 5, ALLOC_ODT_ENTRY 6,
 * SET_DAQ_PTR 6, WRITE_DAQ 8, SET_DAQ_LIST_MODE 8, START_STOP_DAQ_LIST 4, START_STOP_SYNCH 2
 * (n: byte 1, the key's or the data's length, counted up to the 6 one frame holds; a larger n
 * is the command's own error, ERR_OUT_OF_RANGE). Bytes past the layout are ignored. In a
 * session (connected) every command is answered, checked in this order: a code not in the
 * list (GET_DAQ_EVENT_INFO, GET_DAQ_LIST_INFO, GET_DAQ_LIST_MODE among them) is
 * ERR_CMD_UNKNOWN, whatever is locked; a frame shorter than its layout is ERR_CMD_SYNTAX and
 * nothing is done (it is not read as zero-padded); then the command's own checks, among them
 * ERR_ACCESS_LOCKED for the DAQ list commands (FREE_DAQ .. START_STOP_SYNCH, not the GET_DAQ_*
 * information) while DAQ is locked, and for DOWNLOAD and SET_CAL_PAGE while CAL/PAG is.
 * While not connected only a complete CONNECT is answered; anything else, a CONNECT without
 * its mode byte included, is ignored (no ERR packet can be sent then: the master's CONNECT
 * times out and it sends it again). In a session, a 1-byte CONNECT is ERR_CMD_SYNTAX and the
 * session goes on unchanged. CONNECT's mode (normal or user-defined) makes no difference.
 *
 * The A2L must declare what the slave answers to CONNECT (resources CAL/PAG and DAQ, comm
 * mode basic 0x80: Intel, byte granularity, no slave block mode, GET_COMM_MODE_INFO
 * available; MAX_CTO 8, MAX_DTO 8; protocol and transport layer versions 1), to
 * GET_DAQ_PROCESSOR_INFO (0x13: dynamic DAQ, prescaler and timestamps supported; MAX_DAQ
 * XCP_MAX_DAQ, one event channel, MIN_DAQ 0; key byte 0: default optimisation, address
 * extension free, absolute ODT numbers) and to GET_DAQ_RESOLUTION_INFO (ODT entries of 1 to 7
 * bytes at byte granularity; timestamp mode 0x34: 4 bytes, unit 1 us, per list, not fixed;
 * 1 tick per unit), and its event (0, the control period, event_period_us).
 *
 * Memory: an XCP address (extension 0) is a memory address: memory[0] is at XCP address base
 * (with the application's state as the memory, its link address in the ELF, so that A2L tools
 * can take the addresses from the ELF; base 0: addresses are offsets into the memory). Every
 * address the master sends, by SET_MTA, SHORT_UPLOAD or WRITE_DAQ, becomes the offset
 * address - base into the memory; the object table (xcp_object_t.addr), cal_addr and the
 * cal_write hook work in these offsets. Every access, UPLOAD, SHORT_UPLOAD, DOWNLOAD and
 * WRITE_DAQ alike, must lie wholly inside the objects of the table (contiguous objects may be
 * spanned): any other range, one that starts below base, wraps past 2^32 or leaves the
 * memory among them, is ERR_ACCESS_DENIED, counted in denied, and nothing is read or written.
 * SET_MTA itself accepts any address; the UPLOAD or DOWNLOAD at it is what is denied.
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
 * a 6-byte seed, the first 6 bytes of SipHash-2-4(entropy, "seed" | count | clock | resource):
 * entropy the 16 random bytes of this start (xcp_config_t), count the seeds handed out since
 * xcp_init (4 bytes), clock clock_us() (8 bytes), resource 1 byte; so seeds never repeat
 * within a start, and differ across starts as long as the entropy does (a recorded key does
 * not open the next start). UNLOCK expects the first 6 bytes of
 * SipHash-2-4(secret, "key" | seed | resource) (xcp_key()). Bytes of the 64-bit values, and
 * the count and clock, are little-endian. A wrong key is ERR_ACCESS_LOCKED, is counted, ends
 * the session, and GET_SEED is refused (ERR_ACCESS_DENIED) until clock_us() has advanced
 * lockout_ms * 1000 us from the wrong key's time: time of the slave's own clock, however
 * many events (samples) arrive meanwhile.
 *
 * DAQ: dynamic lists (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY in that order), one
 * event (0, the control period), absolute ODT numbers as packet ids, 7 data bytes per ODT.
 * A list whose mode asks for timestamps (SET_DAQ_LIST_MODE bit 0x10) carries a 4-byte
 * timestamp in microseconds (the time_us of xcp_event) in its first ODT, which then holds 3
 * data bytes: whichever of SET_DAQ_LIST_MODE and WRITE_DAQ comes first, the one that would
 * make the packet longer than XCP_MAX_DTO is ERR_DAQ_CONFIG; no packet is ever longer. A list
 * is started only if the bus can carry it: the bits per second of the other traffic and of
 * every running list's packets, each counted at its worst case (a standard frame of its
 * length with the most stuffing bits: 135 bits for 8 bytes), must stay within max_load_pct of
 * the bitrate (ERR_DAQ_CONFIG otherwise).
 *
 * Work per call is bounded: a command loops over the object table once for each object its
 * byte range (at most 7 bytes) spans; an event writes at most XCP_MAX_ODT packets. Not
 * reentrant for one xcp_t: call xcp_command() and xcp_event() from one context (the
 * application's); clock_us is called from xcp_command() (GET_SEED, UNLOCK).
 *
 * This header is the slave's whole manual; four files implement it. xcp.c: xcp_init(),
 * xcp_command() (the dispatch with the lengths, CONNECT and the session commands, seed & key
 * with xcp_key(), MTA, UPLOAD, SHORT_UPLOAD, DOWNLOAD, the calibration pages); xcp_daq.c: the
 * DAQ list commands and xcp_event(); xcp_budget.c: the bus budget and xcp_bus_load_pct();
 * xcp_memory.c: the access check. xcp_internal.h, what they share, is not part of this
 * interface.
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

/** One measurable or calibratable object: bytes [addr, addr + size) of the memory (addr an
 *  offset into the memory, not an XCP address: XCP address base + addr). */
typedef struct {
    uint32_t addr;
    uint32_t size;
    uint8_t access; /**< XCP_ACCESS_* */
} xcp_object_t;

/** DOWNLOAD of len bytes at addr (an offset into the memory, as cal_addr), inside the
 *  calibration region, the working page selected for XCP access. ecu_working: the controller
 *  runs on the working page. Returns XCP_OK (written) or the XCP error code to answer
 *  (nothing written). */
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
    uint32_t lockout_ms;         /**< GET_SEED refused this long after a wrong key, ms */
    /** The slave's clock, microseconds, never decreasing (the HAL's, not the plant's time;
     *  called with user): the lock-out and the seeds run on it. Required (not NULL). */
    uint64_t (*clock_us)(void *user);
    /** 16 random bytes of this start (the HAL's random source), the seeds' SipHash key:
     *  new at every start, or the seeds of a start come back at the next. */
    uint8_t entropy[SIPHASH_KEY_LEN];
    uint32_t event_period_us;    /**< cycle of event 0, us, > 0 */
    uint32_t bitrate;            /**< bit/s of the bus, > 0 */
    uint32_t base_bits_per_s;    /**< worst-case bits/s of the traffic that is not DAQ */
    uint8_t max_load_pct;        /**< bus load DAQ may bring the total to, 1..100 */
    const xcp_object_t *objects; /**< the access table */
    uint16_t n_objects;
    uint8_t *memory;             /**< the bytes at XCP addresses base .. base + memory_size - 1 */
    uint32_t base;               /**< XCP address of memory[0]; base + memory_size <= 2^32 */
    uint32_t memory_size;
    uint32_t cal_addr;           /**< the calibration region (working page), an offset */
    uint32_t cal_size;
    const uint8_t *cal_reference; /**< the reference page, cal_size bytes */
    xcp_cal_write_fn cal_write;
    xcp_cal_page_fn cal_page;
    void *user;                  /**< handed to the hooks and to clock_us */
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
    uint64_t lockout_until_us;  /**< clock_us() before which GET_SEED is refused */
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
 *  leaves x) for a NULL x, cfg, memory or clock_us, objects NULL with n_objects > 0, a zero
 *  period or bitrate, a load limit outside 1..100, a memory past 2^32 (base + memory_size >
 *  2^32), a calibration region outside the memory, or one (cal_size > 0) without the
 *  reference page and both hooks. */
bool xcp_init(xcp_t *x, const xcp_config_t *cfg);

/** One command frame (id_cmd), data[0..len). Returns true with the response in *res (on
 *  id_res; a positive response or an ERR packet, see the file comment), false when there is
 *  nothing to answer (not connected and not a complete CONNECT, or len not 1..8; *res is then
 *  left as it was). */
bool xcp_command(xcp_t *x, const uint8_t data[], uint8_t len, proto_frame_t *res);

/** The control period's event at time_us: the DAQ packets of the running lists that are due
 *  (while connected), at most max, into out; returns how many (the rest counted in
 *  daq_overload). time_us is the timestamp of the packets and what GET_DAQ_CLOCK answers
 *  until the next event; the seeds and the lock-out do not use it (they use clock_us). */
unsigned xcp_event(xcp_t *x, uint32_t time_us, proto_frame_t out[], unsigned max);

/** Bus load in percent the traffic and the running lists take, worst case (see the file
 *  comment). */
float xcp_bus_load_pct(const xcp_t *x);

/** The key UNLOCK expects for seed and resource (what a master computes). */
void xcp_key(const uint8_t secret[SIPHASH_KEY_LEN], const uint8_t seed[XCP_SEED_LEN],
             uint8_t resource, uint8_t key[XCP_KEY_LEN]);

#endif /* XCP_H */
