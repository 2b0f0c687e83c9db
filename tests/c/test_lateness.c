/** @file test_lateness.c @brief The timer backends' wake-up lateness histogram. */
#include "test_common.h"

#include "lateness.h"

static void percentiles_of_a_known_distribution(void **state)
{
    (void)state;
    uint32_t bins[100];
    lateness_hist_t h;
    lateness_init(&h, bins, 100U);
    assert_int_equal(lateness_percentile(&h, 500U), 0); /* empty */
    for (int64_t v = 1; v <= 100; v++) {                /* 1..99 us, and one clipped to 99 */
        lateness_add(&h, v);
    }
    assert_int_equal(h.total, 100);
    assert_int_equal(lateness_percentile(&h, 500U), 50);
    assert_int_equal(lateness_percentile(&h, 990U), 99);
    assert_int_equal(lateness_percentile(&h, 1001U), 0); /* no bin holds more than all */
    assert_int_equal(h.max_us, 100); /* the true maximum; only its bin is clipped */
}

static void early_counts_as_zero_and_late_is_binned_last(void **state)
{
    (void)state;
    uint32_t bins[8];
    lateness_hist_t h;
    lateness_init(&h, bins, 8U);
    lateness_add(&h, -5);
    lateness_add(&h, 1000000);
    assert_int_equal(bins[0], 1);
    assert_int_equal(bins[7], 1);
    assert_int_equal(h.max_us, 1000000);
    assert_int_equal(lateness_percentile(&h, 500U), 0);
    assert_int_equal(lateness_percentile(&h, 1000U), 7);
    lateness_add(&h, (int64_t)1 << 40); /* beyond 32 bits of microseconds: saturates */
    assert_int_equal(h.max_us, UINT32_MAX);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(percentiles_of_a_known_distribution),
        cmocka_unit_test(early_counts_as_zero_and_late_is_binned_last),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
