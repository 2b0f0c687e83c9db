/** @file test_ctl_math.c @brief sat, clamp, finiteness and binomials. */
#include "test_common.h"

#include "ctl_math.h"

static void sat_at_and_around_the_edges(void **state)
{
    (void)state;
    assert_near(ctl_sat(0.0f), 0.0f, 0.0f);
    assert_near(ctl_sat(0.5f), 0.5f, 0.0f);
    assert_near(ctl_sat(-0.5f), -0.5f, 0.0f);
    assert_near(ctl_sat(1.0f), 1.0f, 0.0f);
    assert_near(ctl_sat(-1.0f), -1.0f, 0.0f);
    assert_near(ctl_sat(nextafterf(1.0f, 0.0f)), nextafterf(1.0f, 0.0f), 0.0f);
    assert_near(ctl_sat(nextafterf(1.0f, 2.0f)), 1.0f, 0.0f);
    assert_near(ctl_sat(nextafterf(-1.0f, -2.0f)), -1.0f, 0.0f);
    assert_near(ctl_sat(1e30f), 1.0f, 0.0f);
    assert_near(ctl_sat(-INFINITY), -1.0f, 0.0f);
    assert_true(isnan(ctl_sat(NAN)));
}

static void clamp_keeps_inside_values(void **state)
{
    (void)state;
    assert_near(ctl_clampf(2.0f, -1.0f, 3.0f), 2.0f, 0.0f);
    assert_near(ctl_clampf(-2.0f, -1.0f, 3.0f), -1.0f, 0.0f);
    assert_near(ctl_clampf(4.0f, -1.0f, 3.0f), 3.0f, 0.0f);
    assert_near(ctl_clampf(3.0f, -1.0f, 3.0f), 3.0f, 0.0f);
}

static void finiteness(void **state)
{
    (void)state;
    const float ok[] = {0.0f, -1e38f, 1e-45f};
    const float bad[] = {0.0f, NAN, 1.0f};
    const float inf[] = {INFINITY};
    assert_true(ctl_is_finite(3.0f));
    assert_false(ctl_is_finite(NAN));
    assert_false(ctl_is_finite(-INFINITY));
    assert_true(ctl_all_finite(ok, 3U));
    assert_false(ctl_all_finite(bad, 3U));
    assert_true(ctl_all_finite(bad, 1U));
    assert_false(ctl_all_finite(inf, 1U));
    assert_true(ctl_all_finite(inf, 0U));
}

static void binomials(void **state)
{
    (void)state;
    assert_near(ctl_binomial(0U, 0U), 1.0f, 0.0f);
    assert_near(ctl_binomial(3U, 0U), 1.0f, 0.0f);
    assert_near(ctl_binomial(3U, 1U), 3.0f, 0.0f);
    assert_near(ctl_binomial(3U, 2U), 3.0f, 0.0f);
    assert_near(ctl_binomial(3U, 3U), 1.0f, 0.0f);
    assert_near(ctl_binomial(6U, 3U), 20.0f, 0.0f);
    assert_near(ctl_binomial(2U, 3U), 0.0f, 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sat_at_and_around_the_edges),
        cmocka_unit_test(clamp_keeps_inside_values),
        cmocka_unit_test(finiteness),
        cmocka_unit_test(binomials),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
