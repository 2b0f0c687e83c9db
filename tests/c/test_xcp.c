/**
 * @file test_xcp.c
 * @brief The XCP on CAN slave (firmware/comm/xcp.h) and SipHash-2-4: published test vectors,
 *        the session, the commands' lengths and unknown codes, seed & key (the seeds from the
 *        start's entropy, the lock-out in time), the address base, the access table, the
 *        calibration hooks and pages, and malformed commands. The DAQ lists, events,
 *        timestamps and the bus budget are in test_xcp_daq.c; the shared fixture is
 *        xcp_test_util.h.
 */
#include "xcp_test_util.h"

#include "siphash.h"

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
    CMD(&r, 0xF8, 0x00, XCP_RES_CALPAG); /* locked out for lockout_ms (3 ms) */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    now_us += 3000U;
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

/* A wrong key refuses GET_SEED for lockout_ms of the clock the slave is handed, however many
 * events (samples) arrive meanwhile; before any wrong key nothing is refused. */
static void the_lock_out_after_a_wrong_key_runs_on_the_clock_not_on_events(void **state)
{
    (void)state;
    proto_frame_t r;
    proto_frame_t out[4];
    init_slave(0U);
    slave.cfg.lockout_ms = 40000U; /* 40 s */
    CMD(&r, 0xFF, 0x00);
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_DAQ), 8U); /* at time 0: no lock-out yet */
    now_us = 5000000U;
    CMD(&r, 0xF7, 6, 1, 2, 3, 4, 5, 6); /* wrong */
    assert_err(&r, XCP_ERR_ACCESS_LOCKED);
    CMD(&r, 0xFF, 0x00);
    for (unsigned i = 0U; i < 100000U; i++) { /* 10 s of events at 10 kHz */
        (void)xcp_event(&slave, 100U * i, out, 4U);
    }
    CMD(&r, 0xF8, 0x00, XCP_RES_DAQ);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    now_us += 40000000U - 1U;
    CMD(&r, 0xF8, 0x00, XCP_RES_DAQ);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    now_us += 1U;
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_DAQ), 8U);
    /* another wrong key starts it again, from its own time */
    CMD(&r, 0xF7, 6, 1, 2, 3, 4, 5, 6);
    assert_err(&r, XCP_ERR_ACCESS_LOCKED);
    CMD(&r, 0xFF, 0x00);
    now_us += 39999999U;
    CMD(&r, 0xF8, 0x00, XCP_RES_DAQ);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    now_us += 1U;
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_DAQ), 8U);
    assert_int_equal(slave.stats.bad_keys, 2U);
}

static void get_seed_of(uint8_t resource, uint8_t seed[XCP_SEED_LEN])
{
    proto_frame_t r;
    assert_int_equal(CMD(&r, 0xF8, 0x00, resource), 2U + XCP_SEED_LEN);
    assert_int_equal(r.data[1], XCP_SEED_LEN);
    memcpy(seed, &r.data[2], XCP_SEED_LEN);
}

/* The seed is SipHash-2-4 under this start's entropy of "seed", the seeds counter, the clock
 * and the resource: two starts with other entropy at the same clock give other seeds. */
static void seeds_are_siphash_of_this_starts_entropy(void **state)
{
    (void)state;
    proto_frame_t r;
    xcp_config_t c;
    uint8_t first[XCP_SEED_LEN];
    uint8_t other[XCP_SEED_LEN];
    init_slave(0U);
    now_us = 0x0123456789ABCDEFULL;
    CMD(&r, 0xFF, 0x00);
    get_seed_of(XCP_RES_DAQ, first);
    const uint8_t msg[17] = {'s',  'e',  'e',  'd',  0U,   0U,   0U,   0U,         0xEF,
                             0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01, XCP_RES_DAQ};
    const uint64_t h = siphash24(ENTROPY, msg, sizeof msg);
    for (unsigned i = 0U; i < XCP_SEED_LEN; i++) {
        assert_int_equal(first[i], (h >> (8U * i)) & 0xFFU);
    }
    /* the next start, the same clock, other entropy: another first seed */
    make_config(&c, 0U, 0U);
    c.entropy[15] ^= 0x01U;
    assert_true(xcp_init(&slave, &c));
    CMD(&r, 0xFF, 0x00);
    get_seed_of(XCP_RES_DAQ, other);
    assert_memory_not_equal(first, other, XCP_SEED_LEN);
    /* the same entropy would give the same one: the entropy must be new at every start */
    make_config(&c, 0U, 0U);
    assert_true(xcp_init(&slave, &c));
    CMD(&r, 0xFF, 0x00);
    get_seed_of(XCP_RES_DAQ, other);
    assert_memory_equal(first, other, XCP_SEED_LEN);
}

/* One slave never hands out the same seed twice, even with the clock standing still. */
static void a_slave_never_repeats_a_seed(void **state)
{
    (void)state;
    proto_frame_t r;
    static uint8_t seeds[1000][XCP_SEED_LEN];
    init_slave(0U);
    now_us = 77U;
    CMD(&r, 0xFF, 0x00);
    for (unsigned i = 0U; i < 1000U; i++) {
        get_seed_of(XCP_RES_CALPAG, seeds[i]);
    }
    for (unsigned i = 0U; i < 1000U; i++) {
        for (unsigned k = i + 1U; k < 1000U; k++) {
            assert_true(memcmp(seeds[i], seeds[k], XCP_SEED_LEN) != 0);
        }
    }
}

/* xcp_init refuses what the slave could not run: no clock, a memory past 2^32. */
static void xcp_init_refuses_a_config_it_cannot_run(void **state)
{
    (void)state;
    xcp_config_t c;
    proto_frame_t r;
    init_slave(0U);
    make_config(&c, 0U, 0U);
    c.clock_us = NULL;
    assert_false(xcp_init(&slave, &c));
    make_config(&c, 0U, 0xFFFFFFE1U); /* 32 bytes from there pass 2^32 */
    assert_false(xcp_init(&slave, &c));
    make_config(&c, 0U, 0xFFFFFFE0U); /* ending at 2^32 exactly is fine */
    assert_true(xcp_init(&slave, &c));
    connect_unlock();
    assert_int_equal(CMD(&r, 0xF4, 4, 0, 0, 0xFC, 0xFF, 0xFF, 0xFF), 5U); /* the last bytes */
    assert_memory_equal(&r.data[1], (uint8_t *)&mem + 28, 4);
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

/* With base, the master sends memory addresses (memory[0] at base): SHORT_UPLOAD, SET_MTA
 * (UPLOAD, DOWNLOAD) and WRITE_DAQ subtract it; below base or across 2^32 is denied and
 * counted; the calibration hook still gets offsets into memory. */
static void addresses_are_memory_addresses_from_base(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave_at(0U, 0x20001000U);
    connect_unlock();
    assert_int_equal(CMD(&r, 0xF4, 4, 0, 0, 0x04, 0x10, 0x00, 0x20), 5U);
    assert_memory_equal(&r.data[1], (uint8_t *)&mem + 4, 4);
    CMD(&r, 0xF4, 4, 0, 0, 4, 0, 0, 0); /* an offset is no address */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF4, 4, 0, 0, 0xFF, 0x0F, 0x00, 0x20); /* from just below base into memory */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF4, 1, 0, 0, 0xFF, 0x0F, 0x00, 0x20); /* the byte just below base */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF4, 4, 0, 0, 0xFE, 0xFF, 0xFF, 0xFF); /* across 2^32 */
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    assert_int_equal(slave.stats.denied, 4U);
    /* the MTA: UPLOAD moves it on, an address below base is denied */
    assert_int_equal(CMD(&r, 0xF6, 0, 0, 0, 0x00, 0x10, 0x00, 0x20), 1U);
    assert_int_equal(CMD(&r, 0xF5, 4), 5U);
    assert_memory_equal(&r.data[1], (uint8_t *)&mem, 4);
    assert_int_equal(CMD(&r, 0xF5, 4), 5U);
    assert_memory_equal(&r.data[1], (uint8_t *)&mem + 4, 4);
    CMD(&r, 0xF6, 0, 0, 0, 0xFC, 0x0F, 0x00, 0x20);
    CMD(&r, 0xF5, 4);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    /* DOWNLOAD at the address of cal[1]: the hook gets its offset, 24 */
    CMD(&r, 0xF6, 0, 0, 0, 0x18, 0x10, 0x00, 0x20);
    assert_int_equal(CMD(&r, 0xF0, 4, 0x00, 0x00, 0x00, 0x40), 1U);
    assert_int_equal(cal_addr_seen, 24U);
    assert_near(mem.cal[1], 2.0f, 0.0f);
    CMD(&r, 0xF6, 0, 0, 0, 0x18, 0, 0, 0); /* the offset of cal[1]: below base */
    CMD(&r, 0xF0, 4, 0x00, 0x00, 0x40, 0x40);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xF6, 0, 0, 0, 0xFE, 0xFF, 0xFF, 0xFF);
    CMD(&r, 0xF0, 4, 0x00, 0x00, 0x40, 0x40);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    assert_int_equal(cal_calls, 1U);
    assert_int_equal(slave.stats.denied, 7U);
    /* WRITE_DAQ */
    alloc_list(1U, 1U);
    CMD(&r, 0xE2, 0, 0, 0, 0, 0);
    CMD(&r, 0xE1, 0xFF, 4, 0, 0x08, 0, 0, 0);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    CMD(&r, 0xE1, 0xFF, 4, 0, 0xFE, 0xFF, 0xFF, 0xFF);
    assert_err(&r, XCP_ERR_ACCESS_DENIED);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 4, 0, 0x08, 0x10, 0x00, 0x20), 1U);
    assert_int_equal(slave.stats.denied, 9U);
    CMD(&r, 0xE0, 0x00, 0, 0, 0, 0, 1, 0);
    assert_int_equal(CMD(&r, 0xDE, 0x01, 0, 0), 2U);
    proto_frame_t out[1];
    assert_int_equal(xcp_event(&slave, 1U, out, 1U), 1U);
    assert_int_equal(out[0].len, 5U);
    assert_memory_equal(&out[0].data[1], &mem.meas[2], 4);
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

static void a_read_across_the_start_of_the_pages_takes_each_byte_from_its_page(void **state)
{
    (void)state;
    proto_frame_t r;
    xcp_config_t c;
    /* the object right before the calibration region readable too: one read spans both */
    static const xcp_object_t touching[] = {
        {0U, 16U, XCP_ACCESS_READ}, {16U, 4U, XCP_ACCESS_READ}, {20U, 12U, XCP_ACCESS_CAL}};
    make_config(&c, 0U, 0U);
    c.objects = touching;
    c.n_objects = 3U;
    assert_true(xcp_init(&slave, &c));
    mem.hidden = 0x44332211U;
    connect_unlock();
    CMD(&r, 0xEB, 0x02, 0, 0); /* XCP reads page 0, the reference */
    assert_int_equal(CMD(&r, 0xF4, 7, 0, 0, 17, 0, 0, 0), 8U);
    static const uint8_t want[7] = {0x22, 0x33, 0x44, 0xAB, 0xAB, 0xAB, 0xAB};
    assert_memory_equal(&r.data[1], want, 7); /* 17..19 the memory, 20..23 the reference */
    CMD(&r, 0xEB, 0x02, 0, 1); /* and the working page */
    assert_int_equal(CMD(&r, 0xF4, 7, 0, 0, 17, 0, 0, 0), 8U);
    assert_memory_equal(&r.data[4], (const uint8_t *)&mem.cal[0], 4);
}

static bool implemented(uint8_t code)
{
    static const uint8_t codes[] = {0xFF, 0xFE, 0xFD, 0xFC, 0xFB, 0xFA, 0xF8, 0xF7, 0xF6,
                                    0xF5, 0xF4, 0xF0, 0xEB, 0xEA, 0xE2, 0xE1, 0xE0, 0xDE,
                                    0xDD, 0xDC, 0xDA, 0xD9, 0xD6, 0xD5, 0xD4, 0xD3};
    bool found = false;
    for (unsigned i = 0U; i < sizeof codes; i++) {
        found = found || (codes[i] == code);
    }
    return found;
}

/* A code the slave does not implement (GET_DAQ_EVENT_INFO, GET_DAQ_LIST_INFO,
 * GET_DAQ_LIST_MODE among them) is ERR_CMD_UNKNOWN, locked or not; only the implemented DAQ
 * list commands answer ERR_ACCESS_LOCKED while DAQ is locked. */
static void unimplemented_commands_are_unknown_whatever_is_locked(void **state)
{
    (void)state;
    proto_frame_t r;
    static const uint8_t daq_cmds[] = {0xD3, 0xD4, 0xD5, 0xD6, 0xDD, 0xDE, 0xE0, 0xE1, 0xE2};
    init_slave(0U);
    for (unsigned pass = 0U; pass < 2U; pass++) {
        if (pass == 0U) {
            CMD(&r, 0xFF, 0x00); /* everything locked */
        } else {
            connect_unlock();
        }
        for (unsigned c = 0U; c < 256U; c++) {
            if (!implemented((uint8_t)c)) {
                assert_int_equal(CMD(&r, (uint8_t)c, 0, 0, 0, 0, 0, 0, 0), 2U);
                assert_err(&r, XCP_ERR_CMD_UNKNOWN);
            }
        }
    }
    CMD(&r, 0xFE);
    CMD(&r, 0xFF, 0x00);
    for (unsigned i = 0U; i < sizeof daq_cmds; i++) {
        CMD(&r, daq_cmds[i], 0x01, 0, 0, 0, 0, 1, 0);
        assert_err(&r, XCP_ERR_ACCESS_LOCKED);
    }
    assert_int_equal(CMD(&r, 0xDA), 8U); /* the DAQ information is not locked */
    assert_int_equal(CMD(&r, 0xD9), 8U);
    assert_int_equal(CMD(&r, 0xDC), 8U);
}

/* Every implemented command with more than its code in the ASAM layout, complete. */
static const struct {
    uint8_t len;
    uint8_t d[8];
} complete[] = {
    {2U, {0xFF, 0x00}},                                     /* CONNECT */
    {2U, {0xFA, 0x01}},                                     /* GET_ID */
    {3U, {0xF8, 0x00, XCP_RES_CALPAG}},                     /* GET_SEED */
    {8U, {0xF7, 6, 1, 2, 3, 4, 5, 6}},                      /* UNLOCK */
    {8U, {0xF6, 0, 0, 0, 4, 0, 0, 0}},                      /* SET_MTA */
    {2U, {0xF5, 4}},                                        /* UPLOAD */
    {8U, {0xF4, 4, 0, 0, 4, 0, 0, 0}},                      /* SHORT_UPLOAD */
    {6U, {0xF0, 4, 0, 0, 0x80, 0x3F}},                      /* DOWNLOAD */
    {4U, {0xEB, 0x03, 0, 0}},                               /* SET_CAL_PAGE */
    {3U, {0xEA, 0x01, 0}},                                  /* GET_CAL_PAGE */
    {4U, {0xD5, 0, 1, 0}},                                  /* ALLOC_DAQ */
    {5U, {0xD4, 0, 0, 0, 1}},                               /* ALLOC_ODT */
    {6U, {0xD3, 0, 0, 0, 0, 1}},                            /* ALLOC_ODT_ENTRY */
    {6U, {0xE2, 0, 0, 0, 0, 0}},                            /* SET_DAQ_PTR */
    {8U, {0xE1, 0xFF, 4, 0, 0, 0, 0, 0}},                   /* WRITE_DAQ */
    {8U, {0xE0, 0x10, 0, 0, 0, 0, 1, 0}},                   /* SET_DAQ_LIST_MODE */
    {4U, {0xDE, 0x02, 0, 0}},                               /* START_STOP_DAQ_LIST */
    {2U, {0xDD, 0x00}},                                     /* START_STOP_SYNCH */
};

/* A command shorter than its ASAM layout is ERR_CMD_SYNTAX and changes nothing (not read as
 * if zero-padded); while disconnected a short CONNECT is not answered and does not connect. */
static void a_truncated_command_is_a_syntax_error_and_does_nothing(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    assert_int_equal(CMD(&r, 0xFF), 0U); /* CONNECT without its mode byte */
    assert_false(slave.connected);
    connect_unlock();
    CMD(&r, 0xF6, 0, 0, 0, 20, 0, 0, 0);
    CMD(&r, 0xF6, 0, 0, 0); /* the 4-byte SET_MTA of the review */
    assert_err(&r, XCP_ERR_CMD_SYNTAX);
    assert_int_equal(slave.mta, 20U);
    alloc_list(1U, 1U);
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_CALPAG), 2U); /* unlocked: no seed */
    for (unsigned c = 0U; c < sizeof complete / sizeof complete[0]; c++) {
        for (unsigned n = 1U; n < complete[c].len; n++) {
            xcp_t before; /* byte copies: padding included, so that memcmp means it */
            xcp_t after;
            memcpy(&before, &slave, sizeof before);
            assert_int_equal(cmd(&r, n, complete[c].d), 2U);
            assert_err(&r, XCP_ERR_CMD_SYNTAX);
            memcpy(&after, &slave, sizeof after);
            after.stats.commands = before.stats.commands;
            after.stats.errors = before.stats.errors;
            assert_memory_equal(&after, &before, sizeof before);
            assert_int_equal(slave.stats.errors, before.stats.errors + 1U);
        }
    }
    /* a key one byte short keeps the seed: the complete one still unlocks */
    uint8_t key[XCP_KEY_LEN];
    CMD(&r, 0xFE);
    CMD(&r, 0xFF, 0x00);
    assert_int_equal(CMD(&r, 0xF8, 0x00, XCP_RES_DAQ), 8U);
    xcp_key(SECRET, &r.data[2], XCP_RES_DAQ, key);
    CMD(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4]);
    assert_err(&r, XCP_ERR_CMD_SYNTAX);
    CMD(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]);
    assert_int_equal(r.data[0], 0xFF);
    assert_int_equal(r.data[1], XCP_RES_CALPAG);
    assert_int_equal(slave.stats.bad_keys, 0U);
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
        cmocka_unit_test(the_lock_out_after_a_wrong_key_runs_on_the_clock_not_on_events),
        cmocka_unit_test(seeds_are_siphash_of_this_starts_entropy),
        cmocka_unit_test(a_slave_never_repeats_a_seed),
        cmocka_unit_test(xcp_init_refuses_a_config_it_cannot_run),
        cmocka_unit_test(without_a_secret_nothing_unlocks),
        cmocka_unit_test(memory_outside_the_table_is_refused),
        cmocka_unit_test(addresses_are_memory_addresses_from_base),
        cmocka_unit_test(calibration_goes_through_the_hooks_and_the_pages),
        cmocka_unit_test(a_read_across_the_start_of_the_pages_takes_each_byte_from_its_page),
        cmocka_unit_test(a_truncated_command_is_a_syntax_error_and_does_nothing),
        cmocka_unit_test(unimplemented_commands_are_unknown_whatever_is_locked),
        cmocka_unit_test(malformed_commands_do_not_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
