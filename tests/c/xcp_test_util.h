/**
 * @file xcp_test_util.h
 * @brief Shared fixture of the XCP slave tests (test_xcp.c, test_xcp_daq.c): a slave over a
 *        small memory with its access table, the fake clock, the secret and the start's
 *        entropy, the calibration hooks, the configuration and slave setup, the
 *        command-sending helper and CMD macro, the error assertion, connect-and-unlock and
 *        the DAQ list allocation. Each test program includes it once; everything is static
 *        (the functions static inline, so that a program using only some of them still
 *        builds with -Wall -Werror).
 */
#ifndef XCP_TEST_UTIL_H
#define XCP_TEST_UTIL_H

#include "test_common.h"

#include "xcp.h"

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
static uint32_t cal_addr_seen; /* the address the write hook was last given */
static uint8_t cal_answer;     /* what the write hook answers */
static uint8_t page_answer;
static uint64_t now_us; /* the clock the slave is handed */

static inline uint64_t fake_clock(void *user)
{
    (void)user;
    return now_us;
}

static inline uint8_t hook_write(void *user, uint32_t addr, const uint8_t data[], uint8_t len,
                                 bool ecu_working)
{
    (void)user;
    (void)ecu_working;
    cal_calls++;
    cal_addr_seen = addr;
    if (cal_answer == XCP_OK) {
        memcpy((uint8_t *)&mem + addr, data, len);
    }
    return cal_answer;
}

static inline uint8_t hook_page(void *user, uint8_t page)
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
static const uint8_t ENTROPY[16] = {0x9E, 0x37, 0x79, 0xB9, 0x7F, 0x4A, 0x7C, 0x15,
                                    0xF3, 0x9C, 0xC0, 0x60, 0x5C, 0xED, 0xC8, 0x34};

/* The configuration of the test slave: memory at XCP address base, the other traffic
 * base_bits per second. */
static inline void make_config(xcp_config_t *cfg, uint32_t base_bits, uint32_t base)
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
    c.lockout_ms = 3U;
    c.clock_us = fake_clock;
    memcpy(c.entropy, ENTROPY, sizeof ENTROPY);
    c.event_period_us = 1000U;
    c.bitrate = 1000000U;
    c.base_bits_per_s = base_bits;
    c.max_load_pct = 100U;
    c.objects = table;
    c.n_objects = 3U;
    c.memory = (uint8_t *)&mem;
    c.memory_size = 32U;
    c.base = base;
    c.cal_addr = 20U;
    c.cal_size = 12U;
    c.cal_reference = mem.ref;
    c.cal_write = hook_write;
    c.cal_page = hook_page;
    c.name = "rbfctl";
    *cfg = c;
}

static inline void init_slave_at(uint32_t base_bits, uint32_t base)
{
    xcp_config_t c;
    make_config(&c, base_bits, base);
    assert_true(xcp_init(&slave, &c));
    now_us = 0U;
    cal_calls = 0U;
    cal_addr_seen = 0U;
    cal_answer = XCP_OK;
    page_answer = XCP_OK;
}

static inline void init_slave(uint32_t base_bits)
{
    init_slave_at(base_bits, 0U);
}

/* Send a command; returns the response length (0: none); r gets the response. */
static inline unsigned cmd(proto_frame_t *r, unsigned n, const uint8_t *d)
{
    memset(r, 0, sizeof *r);
    return xcp_command(&slave, d, (uint8_t)n, r) ? r->len : 0U;
}

#define CMD(r, ...)                                                                              \
    cmd((r), sizeof((const uint8_t[]){__VA_ARGS__}), (const uint8_t[]){__VA_ARGS__})

static inline void assert_err(const proto_frame_t *r, uint8_t code)
{
    assert_int_equal(r->len, 2);
    assert_int_equal(r->data[0], 0xFE);
    assert_int_equal(r->data[1], code);
}

static inline void connect_unlock(void)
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

/* FREE, ALLOC_DAQ 1, ALLOC_ODT 0 n, entries per ODT. */
static inline void alloc_list(unsigned n_odt, unsigned entries)
{
    proto_frame_t r;
    assert_int_equal(CMD(&r, 0xD6), 1U);
    assert_int_equal(CMD(&r, 0xD5, 0, 1, 0), 1U);
    assert_int_equal(CMD(&r, 0xD4, 0, 0, 0, (uint8_t)n_odt), 1U);
    for (unsigned j = 0U; j < n_odt; j++) {
        assert_int_equal(CMD(&r, 0xD3, 0, 0, 0, (uint8_t)j, (uint8_t)entries), 1U);
    }
}

#endif /* XCP_TEST_UTIL_H */
