/** @file test_crc8.c @brief CRC-8/SAE-J1850 against its published check value. */
#include "test_common.h"

#include "crc8.h"

static void check_value(void **state)
{
    (void)state;
    const uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    assert_int_equal(crc8(msg, sizeof msg), 0x4B);
}

static void incremental_equals_one_shot(void **state)
{
    (void)state;
    const uint8_t msg[] = {0x00, 0xFF, 0x55, 0x11, 0x22, 0x33, 0xBB, 0xCC};
    uint8_t c = crc8_update(CRC8_INIT, msg, 3U);
    c = crc8_update(c, &msg[3], 5U);
    assert_int_equal(crc8_final(c), crc8(msg, sizeof msg));
}

static void detects_every_single_bit_error(void **state)
{
    (void)state;
    uint8_t msg[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    const uint8_t good = crc8(msg, 8U);
    for (unsigned bit = 0U; bit < 64U; bit++) {
        msg[bit / 8U] ^= (uint8_t)(1U << (bit % 8U));
        assert_int_not_equal(crc8(msg, 8U), good);
        msg[bit / 8U] ^= (uint8_t)(1U << (bit % 8U));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(check_value),
        cmocka_unit_test(incremental_equals_one_shot),
        cmocka_unit_test(detects_every_single_bit_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
