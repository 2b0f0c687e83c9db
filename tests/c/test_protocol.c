/** @file test_protocol.c @brief Sample assembly, CRC, counter rules and value checks. */
#include "test_common.h"

#include "protocol.h"

static proto_rx_t rx;

static int setup(void **state)
{
    (void)state;
    proto_rx_init(&rx, 2U);
    return 0;
}

/* Send a whole sample; returns whether it completed. */
static bool send_sample(uint8_t counter, uint32_t t_us, float x1, float x2, uint8_t flags,
                        proto_sample_t *out)
{
    proto_frame_t f[3];
    bool done = false;
    proto_encode_plant_time(&f[0], counter, t_us, 2U, flags);
    proto_encode_plant_x(&f[1], 0U, counter, x1);
    proto_encode_plant_x(&f[2], 1U, counter, x2);
    for (unsigned i = 0U; i < 3U; i++) {
        done = proto_rx_frame(&rx, f[i].id, f[i].len, f[i].data, out) || done;
    }
    return done;
}

static void a_good_sample_is_assembled(void **state)
{
    (void)state;
    proto_sample_t s;
    assert_true(send_sample(7U, 123456U, 0.25f, -1.5f, 0U, &s));
    assert_int_equal(s.counter, 7);
    assert_int_equal(s.time_us, 123456U);
    assert_near(s.x[0], 0.25f, 0.0f);
    assert_near(s.x[1], -1.5f, 0.0f);
    assert_int_equal(rx.stats.samples, 1);
    /* order of frames within a sample does not matter */
    proto_frame_t f[3];
    proto_encode_plant_x(&f[0], 1U, 8U, 2.0f);
    proto_encode_plant_time(&f[1], 8U, 124456U, 2U, 0U);
    proto_encode_plant_x(&f[2], 0U, 8U, 1.0f);
    assert_false(proto_rx_frame(&rx, f[0].id, 8U, f[0].data, &s));
    assert_false(proto_rx_frame(&rx, f[1].id, 8U, f[1].data, &s));
    assert_true(proto_rx_frame(&rx, f[2].id, 8U, f[2].data, &s));
    assert_near(s.x[1], 2.0f, 0.0f);
}

static void crc_length_and_id_are_checked(void **state)
{
    (void)state;
    proto_sample_t s;
    proto_frame_t f;
    proto_encode_plant_x(&f, 0U, 1U, 1.0f);
    f.data[4] ^= 0x01U;
    assert_false(proto_rx_frame(&rx, f.id, 8U, f.data, &s));
    assert_int_equal(rx.stats.bad_crc, 1);
    proto_encode_plant_x(&f, 0U, 1U, 1.0f);
    assert_false(proto_rx_frame(&rx, f.id, 7U, f.data, &s));
    assert_int_equal(rx.stats.bad_length, 1);
    assert_false(proto_rx_frame(&rx, 0x103U, 8U, f.data, &s)); /* X3: not for order 2 */
    assert_false(proto_rx_frame(&rx, 0x7FFU, 8U, f.data, &s));
    assert_int_equal(rx.stats.unknown_id, 2);
    assert_int_equal(rx.stats.samples, 0);
}

static void counters_must_advance(void **state)
{
    (void)state;
    proto_sample_t s;
    assert_true(send_sample(10U, 1000U, 0.0f, 0.0f, 0U, &s));
    assert_false(send_sample(10U, 2000U, 0.0f, 0.0f, 0U, &s)); /* repeated */
    assert_int_equal(rx.stats.bad_counter, 3);
    assert_false(send_sample(9U, 2000U, 0.0f, 0.0f, 0U, &s)); /* one behind */
    assert_int_equal(rx.stats.bad_counter, 6);
    assert_true(send_sample(12U, 3000U, 0.0f, 0.0f, 0U, &s)); /* a gap is fine */
    assert_true(send_sample(139U, 4000U, 0.0f, 0.0f, 0U, &s)); /* 127 ahead: fine */
    assert_false(send_sample(12U, 5000U, 0.0f, 0.0f, 0U, &s)); /* 129 ahead = behind */
    /* wrap-around */
    for (unsigned c = 140U; c < 260U; c++) {
        assert_true(send_sample((uint8_t)c, 6000U + c, 0.0f, 0.0f, 0U, &s));
    }
    /* after a resync (stale fault) or a restart any counter is accepted */
    proto_rx_resync(&rx);
    assert_true(send_sample(3U, 1U, 0.0f, 0.0f, 0U, &s));
    assert_true(send_sample(200U, 1U, 0.0f, 0.0f, PROTO_FLAG_RESTART, &s));
}

/* Sample 11, sample 12, a lone restart frame, sample 11 again: the replayed old sample must not
 * reach the controller (the restart took effect with its first frame, before the fix). */
static void a_lone_restart_frame_does_not_admit_an_old_sample(void **state)
{
    (void)state;
    proto_sample_t s;
    proto_frame_t f;
    assert_true(send_sample(11U, 11000U, 0.0f, 0.0f, 0U, &s));
    assert_true(send_sample(12U, 12000U, 0.0f, 0.0f, 0U, &s));
    proto_encode_plant_time(&f, 0U, 0U, 2U, PROTO_FLAG_RESTART);
    assert_false(proto_rx_frame(&rx, f.id, 8U, f.data, &s));
    const uint32_t bad_before = rx.stats.bad_counter;
    assert_false(send_sample(11U, 11000U, 0.0f, 0.0f, 0U, &s));
    assert_int_equal(rx.stats.bad_counter, bad_before + 3U);
    assert_int_equal(rx.stats.samples, 2);
    /* the x frames of the restart sample with a stale counter are not accepted alone either */
    proto_encode_plant_x(&f, 0U, 0U, 1.0f);
    assert_false(proto_rx_frame(&rx, f.id, 8U, f.data, &s));
    /* a complete restart sample does take effect, and from then on its counters count */
    assert_true(send_sample(0U, 0U, 0.0f, 0.0f, PROTO_FLAG_RESTART, &s));
    assert_true(send_sample(1U, 1000U, 0.0f, 0.0f, 0U, &s));
    /* a restart sample spoilt by a bad value leaves the history as it was */
    assert_false(send_sample(50U, 0U, NAN, 0.0f, PROTO_FLAG_RESTART, &s));
    assert_false(send_sample(1U, 1000U, 0.0f, 0.0f, 0U, &s)); /* the same counter as the last */
    assert_true(send_sample(2U, 2000U, 0.0f, 0.0f, 0U, &s));
}

static void bad_values_spoil_the_sample(void **state)
{
    (void)state;
    proto_sample_t s;
    assert_false(send_sample(1U, 0U, NAN, 0.0f, 0U, &s));
    assert_false(send_sample(2U, 0U, 0.0f, -INFINITY, 0U, &s));
    assert_int_equal(rx.stats.bad_value, 2);
    proto_frame_t f;
    proto_encode_plant_time(&f, 4U, 0U, 3U, 0U); /* NStates 3 for an order-2 receiver */
    assert_false(proto_rx_frame(&rx, f.id, 8U, f.data, &s));
    assert_int_equal(rx.stats.bad_value, 3);
    /* any finite single-precision state is a value (a plant in Pa, 1e5, too): the DBC's
     * range is the float's, the design's DBC gives the plant's own */
    assert_true(send_sample(5U, 0U, 1.0e5f, -3.4e38f, 0U, &s));
    assert_true(send_sample(6U, 0U, 3.4e38f, 0.0f, 0U, &s));
    assert_int_equal(rx.stats.samples, 2);
}

/* FlagsReserved (PLANT_TIME bits 58..63, byte 7 bits 2..7) must be 0: the DBC's range [0|0]
 * reads to cantools as no range, so the generated check accepted 0..63 and used the sample.
 * Each reserved bit alone spoils the sample (bad_value), and the next good one is used. */
static void each_reserved_plant_time_flag_spoils_the_sample(void **state)
{
    (void)state;
    proto_sample_t s;
    uint8_t counter = 1U;
    for (unsigned bit = 0U; bit < 6U; bit++) {
        const uint8_t flags = (uint8_t)(1U << (2U + bit));
        proto_frame_t f;
        proto_encode_plant_time(&f, counter, 1000U, 2U, flags);
        assert_int_equal(f.data[7], flags); /* signal bit 58 + bit of the frame, CRC sealed */
        assert_false(send_sample(counter, 1000U * counter, 0.5f, 0.25f, flags, &s));
        assert_int_equal(rx.stats.bad_value, bit + 1U);
        assert_int_equal(rx.stats.samples, bit);
        counter++;
        assert_true(send_sample(counter, 1000U * counter, 0.5f, 0.25f, PROTO_FLAG_LOCKSTEP, &s));
        assert_int_equal(s.counter, counter);
        assert_int_equal(rx.stats.bad_value, bit + 1U);
        counter++;
    }
    /* all six at once, and with the defined flags, too */
    assert_false(send_sample(counter, 0U, 0.0f, 0.0f, 0xFFU, &s));
    assert_int_equal(rx.stats.bad_value, 7);
    assert_int_equal(rx.stats.samples, 6);
}

static void a_state_frame_with_its_reserved_bytes_set_spoils_the_sample(void **state)
{
    (void)state;
    proto_sample_t s;
    proto_frame_t f[3];
    for (unsigned byte = 2U; byte < 4U; byte++) { /* Reserved: bits 16..31 of PLANT_X1..X4 */
        const uint8_t counter = (uint8_t)(1U + 2U * (byte - 2U));
        proto_encode_plant_time(&f[0], counter, 1000U * counter, 2U, 0U);
        proto_encode_plant_x(&f[1], 0U, counter, 0.5f);
        proto_encode_plant_x(&f[2], 1U, counter, 0.25f);
        f[2].data[byte] = 0x01U;
        f[2].data[1] = proto_frame_crc(f[2].id, f[2].data); /* sealed: only the value is bad */
        bool done = false;
        for (unsigned i = 0U; i < 3U; i++) {
            done = proto_rx_frame(&rx, f[i].id, f[i].len, f[i].data, &s) || done;
        }
        assert_false(done);
        assert_int_equal(rx.stats.bad_value, byte - 1U);
        assert_true(send_sample((uint8_t)(counter + 1U), 1000U * (counter + 1U), 0.5f, 0.25f,
                                0U, &s));
    }
}

static void incomplete_samples_are_counted(void **state)
{
    (void)state;
    proto_sample_t s;
    proto_frame_t f;
    proto_encode_plant_time(&f, 1U, 0U, 2U, 0U);
    assert_false(proto_rx_frame(&rx, f.id, 8U, f.data, &s));
    assert_false(proto_rx_frame(&rx, f.id, 8U, f.data, &s)); /* the same part twice */
    assert_int_equal(rx.stats.bad_counter, 1);
    assert_true(send_sample(2U, 1000U, 0.0f, 0.0f, 0U, &s)); /* sample 1 never finished */
    assert_int_equal(rx.stats.incomplete, 1);
}

static void actuator_frame_layout(void **state)
{
    (void)state;
    proto_frame_t f;
    proto_encode_actuator(&f, 5U, -2.5f, PROTO_STATUS_SWITCHING, 77U);
    assert_int_equal(f.id, PROTO_ID_ACTUATOR);
    assert_int_equal(f.len, 8);
    assert_int_equal(f.data[0], 5);
    assert_int_equal(f.data[1], proto_frame_crc(f.id, f.data));
    float u;
    memcpy(&u, &f.data[2], sizeof u); /* little-endian float32 at bytes 2..5 (DBC: 16|32@1-) */
    assert_near(u, -2.5f, 0.0f);
    assert_int_equal(f.data[6], PROTO_STATUS_SWITCHING);
    assert_int_equal(f.data[7], 77);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(a_good_sample_is_assembled, setup),
        cmocka_unit_test_setup(crc_length_and_id_are_checked, setup),
        cmocka_unit_test_setup(counters_must_advance, setup),
        cmocka_unit_test_setup(a_lone_restart_frame_does_not_admit_an_old_sample, setup),
        cmocka_unit_test_setup(bad_values_spoil_the_sample, setup),
        cmocka_unit_test_setup(each_reserved_plant_time_flag_spoils_the_sample, setup),
        cmocka_unit_test_setup(a_state_frame_with_its_reserved_bytes_set_spoils_the_sample, setup),
        cmocka_unit_test_setup(incomplete_samples_are_counted, setup),
        cmocka_unit_test(actuator_frame_layout),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
