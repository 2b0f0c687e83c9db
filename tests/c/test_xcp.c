/**
 * @file test_xcp.c
 * @brief The XCP on CAN slave (firmware/comm/xcp.h) and SipHash-2-4: published test vectors,
 *        the session, seed & key with lock-out, the access table, the calibration hooks, the
 *        DAQ allocation sequence, the bus budget and the event's packets.
 */
#include "test_common.h"

#include "siphash.h"
#include "xcp.h"

/* ---- SipHash-2-4: vectors of the reference implementation (veorq/SipHash, vectors.h,
 * vectors_sip64), key 00..0f, message 00 01 .. of each length; outputs as printed there
 * (the bytes of the 64-bit value, little-endian) ---- */
static const struct {
    unsigned len;
    uint8_t out[8];
} vectors[] = {
    {0U, {0x31, 0x0e, 0x0e, 0xdd, 0x47, 0xdb, 0x6f, 0x72}},
    {1U, {0xfd, 0x67, 0xdc, 0x93, 0xc5, 0x39, 0xf8, 0x74}},
    {2U, {0x5a, 0x4f, 0xa9, 0xd9, 0x09, 0x80, 0x6c, 0x0d}},
    {3U, {0x2d, 0x7e, 0xfb, 0xd7, 0x96, 0x66, 0x67, 0x85}},
    {4U, {0xb7, 0x87, 0x71, 0x27, 0xe0, 0x94, 0x27, 0xcf}},
    {5U, {0x8d, 0xa6, 0x99, 0xcd, 0x64, 0x55, 0x76, 0x18}},
    {6U, {0xce, 0xe3, 0xfe, 0x58, 0x6e, 0x46, 0xc9, 0xcb}},
    {7U, {0x37, 0xd1, 0x01, 0x8b, 0xf5, 0x00, 0x02, 0xab}},
    {8U, {0x62, 0x24, 0x93, 0x9a, 0x79, 0xf5, 0xf5, 0x93}},
    {15U, {0xe5, 0x45, 0xbe, 0x49, 0x61, 0xca, 0x29, 0xa1}},
    {63U, {0x72, 0x45, 0x06, 0xeb, 0x4c, 0x32, 0x8a, 0x95}},
};

static void siphash_matches_the_reference_vectors(void **state)
{
    (void)state;
    uint8_t key[16];
    uint8_t msg[64];
    for (unsigned i = 0U; i < 64U; i++) {
        msg[i] = (uint8_t)i;
        key[i % 16U] = (uint8_t)(i % 16U);
    }
    for (unsigned v = 0U; v < sizeof vectors / sizeof vectors[0]; v++) {
        const uint64_t h = siphash24(key, msg, vectors[v].len);
        for (unsigned b = 0U; b < 8U; b++) {
            assert_int_equal((h >> (8U * b)) & 0xFFU, vectors[v].out[b]);
        }
    }
}

/* ---- a slave over a small memory ---- */
typedef struct {
    float meas[4];   /* 0..15: readable */
    uint32_t hidden; /* 16..19: in no object */
    float cal[3];    /* 20..31: the working page */
    uint8_t ref[12]; /* the reference page */
} mem_t;

static mem_t mem;
static xcp_t slave;
static unsigned cal_calls;
static uint8_t cal_answer; /* what the write hook answers */
static uint8_t page_answer;

static uint8_t hook_write(void *user, uint32_t addr, const uint8_t data[], uint8_t len,
                          bool ecu_working)
{
    (void)user;
    (void)ecu_working;
    cal_calls++;
    if (cal_answer == XCP_OK) {
        memcpy((uint8_t *)&mem + addr, data, len);
    }
    return cal_answer;
}

static uint8_t hook_page(void *user, uint8_t page)
{
    (void)user;
    (void)page;
    return page_answer;
}

static const xcp_object_t table[] = {
    {0U, 8U, XCP_ACCESS_READ},  /* meas[0..1] */
    {8U, 8U, XCP_ACCESS_READ},  /* meas[2..3], contiguous with the first */
    {20U, 12U, XCP_ACCESS_CAL}, /* cal */
};

static const uint8_t SECRET[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};

static void init_slave(uint32_t base_bits)
{
    xcp_config_t c;
    memset(&c, 0, sizeof c);
    memset(&mem, 0, sizeof mem);
    for (unsigned i = 0U; i < 4U; i++) {
        mem.meas[i] = (float)i + 0.5f;
    }
    mem.cal[0] = 1.0f;
    memset(mem.ref, 0xAB, sizeof mem.ref);
    c.id_cmd = 0x7F0U;
    c.id_res = 0x7F1U;
    memcpy(c.secret, SECRET, sizeof SECRET);
    c.secret_set = true;
    c.protect = XCP_RES_CALPAG | XCP_RES_DAQ;
    c.lockout_events = 3U;
    c.event_period_us = 1000U;
    c.bitrate = 1000000U;
    c.base_bits_per_s = base_bits;
    c.max_load_pct = 100U;
    c.objects = table;
    c.n_objects = 3U;
    c.memory = (uint8_t *)&mem;
    c.memory_size = 32U;
    c.cal_addr = 20U;
    c.cal_size = 12U;
    c.cal_reference = mem.ref;
    c.cal_write = hook_write;
    c.cal_page = hook_page;
    c.name = "rbfctl";
    assert_true(xcp_init(&slave, &c));
    cal_calls = 0U;
    cal_answer = XCP_OK;
    page_answer = XCP_OK;
}

/* Send a command; returns the response length (0: none); r gets the response. */
static unsigned cmd(proto_frame_t *r, unsigned n, const uint8_t *d)
{
    memset(r, 0, sizeof *r);
    return xcp_command(&slave, d, (uint8_t)n, r) ? r->len : 0U;
}

#define CMD(r, ...)                                                                              \
    cmd((r), sizeof((const uint8_t[]){__VA_ARGS__}), (const uint8_t[]){__VA_ARGS__})

static void assert_err(const proto_frame_t *r, uint8_t code)
{
    assert_int_equal(r->len, 2);
    assert_int_equal(r->data[0], 0xFE);
    assert_int_equal(r->data[1], code);
}

static void connect_unlock(void)
{
    proto_frame_t r;
    uint8_t key[XCP_KEY_LEN];
    assert_int_equal(CMD(&r, 0xFF, 0x00), 8U);
    for (uint8_t res = 1U; res <= 4U; res = (uint8_t)(res * 4U)) {
        assert_int_equal(CMD(&r, 0xF8, 0x00, res), 2U + XCP_SEED_LEN);
        xcp_key(SECRET, &r.data[2], res, key);
        assert_int_equal(CMD(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]), 2U);
        assert_int_equal(r.data[0], 0xFF);
    }
    assert_int_equal(r.data[1], 0U); /* nothing locked any more */
}

static void connect_answers_as_classic_can_expects(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    assert_int_equal(CMD(&r, 0xFD), 0U); /* not connected: silence */
    assert_int_equal(CMD(&r, 0xFF, 0x00), 8U);
    const uint8_t want[8] = {0xFF, 0x05, 0x80, 0x08, 0x08, 0x00, 0x01, 0x01};
    assert_memory_equal(r.data, want, 8);
    assert_int_equal(r.id, 0x7F1U);
    assert_int_equal(CMD(&r, 0xFD), 6U); /* GET_STATUS: CAL/PAG and DAQ locked */
    assert_int_equal(r.data[2], XCP_RES_CALPAG | XCP_RES_DAQ);
    CMD(&r, 0xFC); /* SYNCH is answered with ERR_CMD_SYNCH */
    assert_err(&r, XCP_ERR_CMD_SYNCH);
    CMD(&r, 0x12);
    assert_err(&r, XCP_ERR_CMD_UNKNOWN);
    /* GET_ID 1: the A2L name, uploaded from the MTA */
    assert_int_equal(CMD(&r, 0xFA, 0x01), 8U);
    assert_int_equal(r.data[4], 6U);
    assert_int_equal(CMD(&r, 0xF5, 6), 7U);
    assert_memory_equal(&r.data[1], "rbfctl", 6);
    CMD(&r, 0xFE); /* DISCONNECT */
    assert_int_equal(CMD(&r, 0xFD), 0U);
}

static void a_wrong_key_is_counted_ends_the_session_and_locks_out(void **state)
{
    (void)state;
    proto_frame_t r;
    uint8_t key[XCP_KEY_LEN];
    init_slave(0U);
    CMD(&r, 0xFF, 0x00);
    CMD(&r, 0xF7, 6, 1, 2, 3, 4, 5, 6); /* UNLOCK without a seed */
    assert_err(&r, XCP_ERR_SEQUENCE);
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_CALPAG), 8U);
    xcp_key(SECRET, &r.data[2], XCP_RES_CALPAG, key);
    key[5] ^= 0x01U;
    CMD(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]);
    assert_err(&r, XCP_ERR_ACCESS_LOCKED);
    assert_int_equal(slave.stats.bad_keys, 1U);
    assert_int_equal(CMD(&r, 0xFD), 0U); /* the session ended */
    CMD(&r, 0xFF, 0x00);
    CMD(&r, 0xF8, 0x00, XCP_RES_CALPAG); /* locked out for lockout_events events */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    proto_frame_t out[4];
    for (unsigned i = 0U; i < 3U; i++) {
        (void)xcp_event(&slave, 1000U * i, out, 4U);
    }
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_CALPAG), 8U);
    /* two seeds are never the same */
    uint8_t first[XCP_SEED_LEN];
    memcpy(first, &r.data[2], XCP_SEED_LEN);
    CMD(&r, 0xF8, 0x00, XCP_RES_CALPAG);
    assert_memory_not_equal(first, &r.data[2], XCP_SEED_LEN);
    /* the right key for the latest seed unlocks */
    xcp_key(SECRET, &r.data[2], XCP_RES_CALPAG, key);
    CMD(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]);
    assert_int_equal(r.data[0], 0xFF);
    assert_int_equal(r.data[1], XCP_RES_DAQ);
}

static void without_a_secret_nothing_unlocks(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    slave.cfg.secret_set = false;
    CMD(&r, 0xFF, 0x00);
    CMD(&r, 0xF8, 0x00, XCP_RES_DAQ);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
}

static void memory_outside_the_table_is_refused(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    CMD(&r, 0xFF, 0x00);
    /* SHORT_UPLOAD 7 bytes from 4: spans the two contiguous objects */
    assert_int_equal(CMD(&r, 0xF4, 7, 0, 0, 4, 0, 0, 0), 8U);
    assert_memory_equal(&r.data[1], (uint8_t *)&mem + 4, 7);
    CMD(&r, 0xF4, 4, 0, 0, 16, 0, 0, 0); /* the hidden word */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF4, 4, 0, 0, 14, 0, 0, 0); /* runs into it */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF4, 4, 0, 0, 0xFF, 0xFF, 0xFF, 0xFF); /* wraps around */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF4, 4, 0, 1, 0, 0, 0, 0); /* another address extension */
    assert_err(&r, XCP_ERR_OUT_OF_RANGE);
    assert_int_equal(slave.stats.denied, 3U);
    /* DOWNLOAD is locked, then refused outside the calibration objects */
    CMD(&r, 0xF6, 0, 0, 0, 20, 0, 0, 0);
    CMD(&r, 0xF0, 4, 0, 0, 0x80, 0x3F);
    assert_err(&r, XCP_ERR_ACCESS_LOCKED);
    connect_unlock();
    CMD(&r, 0xF6, 0, 0, 0, 0, 0, 0, 0); /* a measurement */
    CMD(&r, 0xF0, 4, 0, 0, 0x80, 0x3F);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    assert_near(mem.meas[0], 0.5f, 0.0f);
    CMD(&r, 0xF6, 0, 0, 0, 30, 0, 0, 0); /* past the page's end */
    CMD(&r, 0xF0, 4, 0, 0, 0x80, 0x3F);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    assert_int_equal(cal_calls, 0U);
}

static void calibration_goes_through_the_hooks_and_the_pages(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    connect_unlock();
    CMD(&r, 0xF6, 0, 0, 0, 24, 0, 0, 0);
    assert_int_equal(CMD(&r, 0xF0, 4, 0x00, 0x00, 0x00, 0x40), 1U); /* 2.0f */
    assert_near(mem.cal[1], 2.0f, 0.0f);
    assert_int_equal(slave.mta, 28U); /* the MTA moved on */
    cal_answer = XCP_ERR_OUT_OF_RANGE; /* the application refuses the next */
    CMD(&r, 0xF0, 4, 0x00, 0x00, 0x40, 0x40);
    assert_err(&r, XCP_ERR_OUT_OF_RANGE);
    assert_near(mem.cal[2], 0.0f, 0.0f);
    assert_int_equal(slave.stats.cal_refused, 1U);
    /* the XCP page 0 reads the reference and cannot be written */
    CMD(&r, 0xEB, 0x02, 0, 0);
    assert_int_equal(CMD(&r, 0xF4, 4, 0, 0, 20, 0, 0, 0), 5U);
    assert_int_equal(r.data[1], 0xAB);
    CMD(&r, 0xF6, 0, 0, 0, 20, 0, 0, 0);
    CMD(&r, 0xF0, 4, 0, 0, 0, 0);
    assert_err(&r, XCP_ERR_WRITE_PROTECTED);
    /* GET_CAL_PAGE; a page that does not exist; the ECU switch refused by the hook */
    CMD(&r, 0xEA, 0x02, 0);
    assert_int_equal(r.data[3], 0U);
    CMD(&r, 0xEB, 0x01, 0, 2);
    assert_err(&r, XCP_ERR_PAGE_NOT_VALID);
    page_answer = XCP_ERR_OUT_OF_RANGE;
    CMD(&r, 0xEB, 0x01, 0, 0);
    assert_err(&r, XCP_ERR_OUT_OF_RANGE);
    CMD(&r, 0xEA, 0x01, 0);
    assert_int_equal(r.data[3], 1U); /* unchanged */
}

/* FREE, ALLOC_DAQ 1, ALLOC_ODT 0 n, entries per ODT. */
static void alloc_list(unsigned n_odt, unsigned entries)
{
    proto_frame_t r;
    assert_int_equal(CMD(&r, 0xD6), 1U);
    assert_int_equal(CMD(&r, 0xD5, 0, 1, 0), 1U);
    assert_int_equal(CMD(&r, 0xD4, 0, 0, 0, (uint8_t)n_odt), 1U);
    for (unsigned j = 0U; j < n_odt; j++) {
        assert_int_equal(CMD(&r, 0xD3, 0, 0, 0, (uint8_t)j, (uint8_t)entries), 1U);
    }
}

static void daq_follows_the_allocation_sequence(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    CMD(&r, 0xFF, 0x00);
    CMD(&r, 0xD6);
    assert_err(&r, XCP_ERR_ACCESS_LOCKED); /* DAQ is locked before UNLOCK */
    connect_unlock();
    CMD(&r, 0xD6);
    CMD(&r, 0xD4, 0, 0, 0, 1); /* ALLOC_ODT before ALLOC_DAQ */
    assert_err(&r, XCP_ERR_SEQUENCE);
    CMD(&r, 0xD5, 0, 5, 0); /* more lists than there are */
    assert_err(&r, XCP_ERR_MEMORY_OVERFLOW);
    CMD(&r, 0xD5, 0, 1, 0);
    CMD(&r, 0xD4, 0, 0, 0, XCP_MAX_ODT + 1U);
    assert_err(&r, XCP_ERR_MEMORY_OVERFLOW);
    CMD(&r, 0xD4, 0, 0, 0, 2);
    CMD(&r, 0xD5, 0, 1, 0); /* ALLOC_DAQ after ALLOC_ODT */
    assert_err(&r, XCP_ERR_SEQUENCE);
    CMD(&r, 0xD3, 0, 0, 0, 0, 2);
    CMD(&r, 0xD3, 0, 0, 0, 1, 1);
    CMD(&r, 0xE2, 0, 0, 0, 0, 0); /* SET_DAQ_PTR list 0 ODT 0 entry 0 */
    CMD(&r, 0xE1, 0xFF, 4, 0, 16, 0, 0, 0); /* WRITE_DAQ of the hidden word */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xE1, 0xFF, 8, 0, 0, 0, 0, 0); /* 8 bytes do not fit an ODT */
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 4, 0, 0, 0, 0, 0), 1U);
    CMD(&r, 0xE1, 0xFF, 4, 0, 4, 0, 0, 0); /* 8 bytes in the ODT */
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 2, 0, 4, 0, 0, 0), 1U);
    CMD(&r, 0xE1, 0xFF, 1, 0, 4, 0, 0, 0); /* past the ODT's entries */
    assert_err(&r, XCP_ERR_OUT_OF_RANGE);
    CMD(&r, 0xE2, 0, 0, 0, 1, 0);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 4, 0, 20, 0, 0, 0), 1U); /* a calibration value */
    /* timestamps: the first ODT (6 bytes) leaves no room for them */
    CMD(&r, 0xE0, 0x10, 0, 0, 0, 0, 1, 0);
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    CMD(&r, 0xE0, 0x02, 0, 0, 0, 0, 1, 0); /* STIM */
    assert_err(&r, XCP_ERR_OUT_OF_RANGE);
    CMD(&r, 0xE0, 0x00, 0, 0, 1, 0, 1, 0); /* event 1 does not exist */
    assert_err(&r, XCP_ERR_OUT_OF_RANGE);
    assert_int_equal(CMD(&r, 0xE0, 0x00, 0, 0, 0, 0, 2, 0), 1U); /* prescaler 2 */
    assert_int_equal(CMD(&r, 0xDE, 0x02, 0, 0), 2U); /* select: FIRST_PID 0 */
    assert_int_equal(r.data[1], 0U);
    assert_int_equal(CMD(&r, 0xDD, 0x01), 1U);
    CMD(&r, 0xFD);
    assert_int_equal(r.data[1] & 0x40U, 0x40U); /* DAQ running */
    CMD(&r, 0xE2, 0, 0, 0, 0, 0);
    assert_err(&r, XCP_ERR_DAQ_ACTIVE);

    proto_frame_t out[4];
    mem.meas[0] = 42.0f;
    assert_int_equal(xcp_event(&slave, 5000U, out, 4U), 2U);
    assert_int_equal(out[0].id, 0x7F1U);
    assert_int_equal(out[0].data[0], 0U);
    assert_int_equal(out[0].len, 7U);
    assert_memory_equal(&out[0].data[1], &mem.meas[0], 4);
    assert_memory_equal(&out[0].data[5], (uint8_t *)&mem + 4, 2);
    assert_int_equal(out[1].data[0], 1U);
    assert_memory_equal(&out[1].data[1], &mem.cal[0], 4);
    assert_int_equal(xcp_event(&slave, 6000U, out, 4U), 0U); /* prescaler 2 */
    assert_int_equal(xcp_event(&slave, 7000U, out, 1U), 1U); /* room for one */
    assert_int_equal(slave.stats.daq_overload, 1U);
    assert_int_equal(slave.stats.daq_packets, 3U);
    CMD(&r, 0xDD, 0x00); /* stop all */
    assert_int_equal(xcp_event(&slave, 8000U, out, 4U), 0U);
}

static void the_timestamp_leads_the_first_odt(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    connect_unlock();
    alloc_list(2U, 1U);
    CMD(&r, 0xE2, 0, 0, 0, 0, 0);
    CMD(&r, 0xE1, 0xFF, 2, 0, 0, 0, 0, 0);
    CMD(&r, 0xE2, 0, 0, 0, 1, 0);
    CMD(&r, 0xE1, 0xFF, 4, 0, 8, 0, 0, 0);
    assert_int_equal(CMD(&r, 0xE0, 0x10, 0, 0, 0, 0, 1, 0), 1U);
    assert_int_equal(CMD(&r, 0xDE, 0x01, 0, 0), 2U); /* start */
    proto_frame_t out[4];
    assert_int_equal(xcp_event(&slave, 0x12345678U, out, 4U), 2U);
    const uint8_t ts[4] = {0x78, 0x56, 0x34, 0x12};
    assert_int_equal(out[0].len, 7U);
    assert_memory_equal(&out[0].data[1], ts, 4);
    assert_memory_equal(&out[0].data[5], &mem.meas[0], 2);
    assert_int_equal(out[1].len, 5U);
    /* GET_DAQ_CLOCK gives the last event's time */
    CMD(&r, 0xDC);
    assert_memory_equal(&r.data[4], ts, 4);
}

static void a_list_the_bus_cannot_carry_is_refused(void **state)
{
    (void)state;
    proto_frame_t r;
    /* the other traffic: 5.7 frames of 135 bits a period at 1 kHz, 77 % of 1 Mbit/s */
    init_slave(769500U);
    connect_unlock();
    alloc_list(2U, 1U);
    for (uint8_t j = 0U; j < 2U; j++) {
        CMD(&r, 0xE2, 0, 0, 0, j, 0);
        CMD(&r, 0xE1, 0xFF, 4, 0, (uint8_t)(4U * j), 0, 0, 0);
    }
    CMD(&r, 0xE0, 0x00, 0, 0, 0, 0, 1, 0);
    /* two 5-byte packets of 105 bits each at 1 kHz: 97.95 %, fits under 100 % */
    assert_int_equal(CMD(&r, 0xDE, 0x01, 0, 0), 2U);
    assert_near(xcp_bus_load_pct(&slave), 97.95f, 0.01f);
    CMD(&r, 0xDE, 0x00, 0, 0);
    slave.cfg.max_load_pct = 90U;
    CMD(&r, 0xDE, 0x01, 0, 0);
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    CMD(&r, 0xDE, 0x02, 0, 0); /* selecting is fine; starting the selection is not */
    CMD(&r, 0xDD, 0x01);
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    /* at a prescaler of 4 it fits: 77 + 5.25 % */
    CMD(&r, 0xE0, 0x00, 0, 0, 0, 0, 4, 0);
    assert_int_equal(CMD(&r, 0xDD, 0x01), 1U);
    assert_near(xcp_bus_load_pct(&slave), 82.2f, 0.01f);
}

static void malformed_commands_do_not_crash(void **state)
{
    (void)state;
    proto_frame_t r;
    uint32_t x = 12345U;
    init_slave(0U);
    connect_unlock();
    for (unsigned i = 0U; i < 200000U; i++) {
        uint8_t d[8];
        for (unsigned b = 0U; b < 8U; b++) {
            d[b] = (uint8_t)test_rand_uniform(&x, 0.0f, 256.0f);
        }
        if (d[0] == 0xFEU) {
            d[0] = 0xFDU; /* stay connected */
        }
        const unsigned n = 1U + (unsigned)test_rand_uniform(&x, 0.0f, 8.0f);
        (void)cmd(&r, (n > 8U) ? 8U : n, d);
        assert_true(r.len <= 8U);
        proto_frame_t out[XCP_MAX_ODT];
        assert_true(xcp_event(&slave, i, out, XCP_MAX_ODT) <= XCP_MAX_ODT);
    }
    assert_near(mem.meas[1], 1.5f, 0.0f); /* measurements are never written */
    assert_int_equal(mem.hidden, 0U);
    assert_int_equal(xcp_command(&slave, (const uint8_t[]){0xFF}, 0U, &r), false);
    assert_int_equal(xcp_command(&slave, (const uint8_t[9]){0xFF}, 9U, &r), false);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(siphash_matches_the_reference_vectors),
        cmocka_unit_test(connect_answers_as_classic_can_expects),
        cmocka_unit_test(a_wrong_key_is_counted_ends_the_session_and_locks_out),
        cmocka_unit_test(without_a_secret_nothing_unlocks),
        cmocka_unit_test(memory_outside_the_table_is_refused),
        cmocka_unit_test(calibration_goes_through_the_hooks_and_the_pages),
        cmocka_unit_test(daq_follows_the_allocation_sequence),
        cmocka_unit_test(the_timestamp_leads_the_first_odt),
        cmocka_unit_test(a_list_the_bus_cannot_carry_is_refused),
        cmocka_unit_test(malformed_commands_do_not_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
