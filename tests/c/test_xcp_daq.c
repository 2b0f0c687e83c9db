/**
 * @file test_xcp_daq.c
 * @brief The XCP on CAN slave's DAQ (firmware/comm/xcp.h): the DAQ list allocation sequence,
 *        the event's packets, the timestamp's room in the first ODT and the bus budget that
 *        refuses a list the bus cannot carry. The session, memory, seed & key, calibration
 *        and the commands' lengths are in test_xcp.c; the shared fixture is xcp_test_util.h.
 */
#include "xcp_test_util.h"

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

/* The room for the PID and the timestamp is checked whichever of SET_DAQ_LIST_MODE and
 * WRITE_DAQ comes first: a timestamped first ODT holds 3 data bytes, never 7. */
static void the_timestamp_room_is_checked_in_either_order(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    connect_unlock();
    alloc_list(1U, 2U);
    assert_int_equal(CMD(&r, 0xE0, 0x10, 0, 0, 0, 0, 1, 0), 1U); /* timestamps first */
    CMD(&r, 0xE2, 0, 0, 0, 0, 0);
    CMD(&r, 0xE1, 0xFF, 7, 0, 0, 0, 0, 0); /* 1 + 4 + 7 bytes would not fit a frame */
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    CMD(&r, 0xE1, 0xFF, 4, 0, 0, 0, 0, 0);
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 2, 0, 0, 0, 0, 0), 1U);
    CMD(&r, 0xE1, 0xFF, 2, 0, 8, 0, 0, 0); /* 2 + 2 bytes: one too many */
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 1, 0, 8, 0, 0, 0), 1U);
    /* without timestamps the ODT is back to 7 bytes; with 7 in it, timestamps are refused */
    assert_int_equal(CMD(&r, 0xE0, 0x00, 0, 0, 0, 0, 1, 0), 1U);
    CMD(&r, 0xE2, 0, 0, 0, 0, 1);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 5, 0, 8, 0, 0, 0), 1U);
    CMD(&r, 0xE0, 0x10, 0, 0, 0, 0, 1, 0);
    assert_err(&r, XCP_ERR_DAQ_CONFIG);
    CMD(&r, 0xE2, 0, 0, 0, 0, 1);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 1, 0, 8, 0, 0, 0), 1U);
    assert_int_equal(CMD(&r, 0xE0, 0x10, 0, 0, 0, 0, 1, 0), 1U);
    assert_int_equal(CMD(&r, 0xDE, 0x01, 0, 0), 2U);
    proto_frame_t out[2];
    memset(out, 0x5A, sizeof out);
    assert_int_equal(xcp_event(&slave, 7U, out, 1U), 1U);
    assert_int_equal(out[0].len, 1U + XCP_TIMESTAMP_LEN + 3U);
    assert_int_equal(out[1].id, 0x5A5A5A5AU); /* nothing written past the frame */
}

/* Even a list made impossible behind the commands' back (the first ODT full and then marked
 * timestamped) never gets a packet longer than XCP_MAX_DTO out of xcp_event. */
static void an_event_never_writes_past_a_frame(void **state)
{
    (void)state;
    proto_frame_t r;
    init_slave(0U);
    connect_unlock();
    alloc_list(1U, 2U);
    CMD(&r, 0xE2, 0, 0, 0, 0, 0);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 4, 0, 0, 0, 0, 0), 1U);
    assert_int_equal(CMD(&r, 0xE1, 0xFF, 3, 0, 4, 0, 0, 0), 1U);
    assert_int_equal(CMD(&r, 0xE0, 0x00, 0, 0, 0, 0, 1, 0), 1U);
    assert_int_equal(CMD(&r, 0xDE, 0x01, 0, 0), 2U);
    slave.daq[0].timestamp = true; /* 1 + 4 + 7 bytes: the state no command can make */
    proto_frame_t out[2];
    memset(out, 0x5A, sizeof out);
    assert_int_equal(xcp_event(&slave, 7U, out, 1U), 1U);
    assert_true(out[0].len <= XCP_MAX_DTO);
    assert_int_equal(out[1].id, 0x5A5A5A5AU);
    assert_int_equal(out[1].len, 0x5AU);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(daq_follows_the_allocation_sequence),
        cmocka_unit_test(the_timestamp_leads_the_first_odt),
        cmocka_unit_test(the_timestamp_room_is_checked_in_either_order),
        cmocka_unit_test(an_event_never_writes_past_a_frame),
        cmocka_unit_test(a_list_the_bus_cannot_carry_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
