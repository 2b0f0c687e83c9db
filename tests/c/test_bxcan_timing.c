/** @file test_bxcan_timing.c @brief bxCAN bit timing: exact rates, sample point, BTR layout. */
#include "test_common.h"

#include "bxcan_timing.h"

/* The bit rate the timing really gives, and its sample point. */
static uint32_t rate_of(uint32_t pclk, const bxcan_timing_t *t)
{
    return pclk / ((uint32_t)t->brp * (1U + t->ts1 + t->ts2));
}

static void the_clock_trees_of_the_firmware(void **state)
{
    (void)state;
    const uint32_t clocks[] = {42000000U, 16000000U};
    const uint32_t rates[] = {500000U, 1000000U};
    for (unsigned c = 0U; c < 2U; c++) {
        for (unsigned r = 0U; r < 2U; r++) {
            bxcan_timing_t t;
            assert_int_equal(bxcan_timing(clocks[c], rates[r], &t), HAL_OK);
            assert_int_equal(rate_of(clocks[c], &t), rates[r]);
            assert_int_equal(clocks[c] % ((uint32_t)t.brp * (1U + t.ts1 + t.ts2) * rates[r]), 0);
            assert_in_range(t.ts1, 1, 16);
            assert_in_range(t.ts2, 1, 8);
            assert_in_range(t.sjw, 1, 4);
            assert_true(t.sjw <= t.ts2);
            /* CiA 301: 87.5 % where the quanta allow it, never below 80 % here */
            assert_in_range(t.sample_permille, 800, 900);
        }
    }
}

static void known_values_at_42_mhz(void **state)
{
    (void)state;
    bxcan_timing_t t;
    assert_int_equal(bxcan_timing(42000000U, 500000U, &t), HAL_OK);
    assert_int_equal(t.brp, 6);
    assert_int_equal(t.ts1, 11);
    assert_int_equal(t.ts2, 2);
    assert_int_equal(t.sample_permille, 857);
    assert_int_equal(bxcan_timing(42000000U, 1000000U, &t), HAL_OK);
    assert_int_equal(t.brp, 3);
    assert_int_equal(bxcan_timing(16000000U, 500000U, &t), HAL_OK);
    assert_int_equal(t.sample_permille, 875);
}

static void btr_fields(void **state)
{
    (void)state;
    const bxcan_timing_t t = {6U, 11U, 2U, 2U, 857U};
    /* BRP-1 in 9:0, TS1-1 in 19:16, TS2-1 in 22:20, SJW-1 in 25:24; normal mode */
    assert_int_equal(bxcan_btr(&t), 5U | (10U << 16) | (1U << 20) | (1U << 24));
}

static void no_exact_timing_is_an_error(void **state)
{
    (void)state;
    bxcan_timing_t t;
    assert_int_equal(bxcan_timing(42000000U, 0U, &t), HAL_ERR_ARG);
    assert_int_equal(bxcan_timing(0U, 500000U, &t), HAL_ERR_ARG);
    /* 42 MHz / 333,333 bit/s is 126.000126 clocks per bit: no whole prescaler */
    assert_int_equal(bxcan_timing(42000000U, 333333U, &t), HAL_ERR_ARG);
    /* more than 25 quanta x 1024 prescaler would be needed */
    assert_int_equal(bxcan_timing(168000000U, 1000U, &t), HAL_ERR_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_clock_trees_of_the_firmware),
        cmocka_unit_test(known_values_at_42_mhz),
        cmocka_unit_test(btr_fields),
        cmocka_unit_test(no_exact_timing_is_an_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
