/** @file test_reference.c @brief Sum-of-sines reference and its derivatives. */
#include "test_common.h"

#include "reference.h"

static void values_and_derivatives(void **state)
{
    (void)state;
    reference_t r;
    float yd[5];
    memset(&r, 0, sizeof r);
    r.n_sines = 1U;
    r.amplitude[0] = 0.5f;
    r.omega_rad_s[0] = 2.0f;
    r.phase_rad[0] = 0.3f;
    r.offset = 0.1f;
    reference_derivatives(&r, 1500000U, 4U, yd); /* t = 1.5 s */
    const double ph = 2.0 * 1.5 + 0.3;
    assert_near(yd[0], 0.1 + 0.5 * sin(ph), 2e-6);
    assert_near(yd[1], 0.5 * 2.0 * cos(ph), 4e-6);
    assert_near(yd[2], -0.5 * 4.0 * sin(ph), 8e-6);
    assert_near(yd[3], -0.5 * 8.0 * cos(ph), 2e-5);
    assert_near(yd[4], 0.5 * 16.0 * sin(ph), 4e-5);
}

static void no_sines_is_the_offset(void **state)
{
    (void)state;
    reference_t r;
    float yd[3] = {9.0f, 9.0f, 9.0f};
    memset(&r, 0, sizeof r);
    r.offset = -0.25f;
    reference_derivatives(&r, 123456789U, 2U, yd);
    assert_near(yd[0], -0.25f, 0.0f);
    assert_near(yd[1], 0.0f, 0.0f);
    assert_near(yd[2], 0.0f, 0.0f);
}

static void long_times_keep_their_fraction(void **state)
{
    (void)state;
    /* t = 3 h + 0.5 ms: the fraction survives the split into seconds and microseconds */
    reference_t r;
    float yd[2];
    memset(&r, 0, sizeof r);
    r.n_sines = 1U;
    r.amplitude[0] = 1.0f;
    r.omega_rad_s[0] = 1.0f;
    const uint64_t t_us = 10800000500ULL;
    reference_derivatives(&r, t_us, 1U, yd);
    const double t = 10800.0005;
    assert_near(yd[0], sin(t), 2e-3); /* w * ulp(10800 s) ~ 1e-3 rad */
}

/* The time's split into whole seconds and microseconds, done in 32-bit steps, gives the
 * numbers the 64-bit division gives, for times up to 2^64 - 1 us (a phase of exactly t). */
static void the_split_of_the_time_is_the_64_bit_divisions(void **state)
{
    (void)state;
    reference_t r;
    float yd[1];
    memset(&r, 0, sizeof r);
    r.n_sines = 1U;
    r.amplitude[0] = 1.0f;
    r.omega_rad_s[0] = 1.0f;
    uint64_t t_us = 1U;
    uint32_t rng = 5U;
    for (unsigned k = 0U; k < 4000U; k++) {
        /* every magnitude: the low bits random, the high ones doubling */
        t_us = (k < 64U) ? ((uint64_t)1U << k) - 1U
                         : ((t_us * 6364136223846793005ULL) +
                            (uint64_t)test_rand_uniform(&rng, 0.0f, 1e6f));
        const uint64_t t = (k % 3U == 0U) ? (t_us >> (k % 61U)) : t_us;
        reference_derivatives(&r, t, 0U, yd);
        const float expect_t =
            (float)(uint32_t)(t / 1000000U) + (float)(uint32_t)(t % 1000000U) * 1e-6f;
        const float expect = sinf(1.0f * expect_t + 0.0f);
        assert_memory_equal(&yd[0], &expect, sizeof expect);
    }
}

static void validity(void **state)
{
    (void)state;
    reference_t r;
    memset(&r, 0, sizeof r);
    assert_true(reference_valid(&r, 2U));
    r.n_sines = REF_MAX_SINES + 1U;
    assert_false(reference_valid(&r, 2U));
    r.n_sines = 1U;
    r.omega_rad_s[0] = NAN;
    assert_false(reference_valid(&r, 2U));
    /* finite fields whose derivatives overflow: A w^4 = 1e3 * (1e10)^4 */
    r.amplitude[0] = 1e3f;
    r.omega_rad_s[0] = 1e10f;
    r.phase_rad[0] = 0.0f;
    assert_true(reference_valid(&r, 1U));
    assert_false(reference_valid(&r, 4U));
    /* an amplitude sum that overflows */
    r.n_sines = 2U;
    r.omega_rad_s[0] = 1.0f;
    r.amplitude[0] = 3e38f;
    r.amplitude[1] = 3e38f;
    r.omega_rad_s[1] = 1.0f;
    assert_false(reference_valid(&r, 0U));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(values_and_derivatives),
        cmocka_unit_test(no_sines_is_the_offset),
        cmocka_unit_test(long_times_keep_their_fraction),
        cmocka_unit_test(the_split_of_the_time_is_the_64_bit_divisions),
        cmocka_unit_test(validity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
