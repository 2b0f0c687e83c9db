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
        cmocka_unit_test(validity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
