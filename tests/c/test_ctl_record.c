/** @file test_ctl_record.c @brief The recorded step layout: names and values agree. */
#include "test_common.h"

#include "ctl_record.h"

static void names_and_values_line_up(void **state)
{
    (void)state;
    ctl_params_t p;
    static ctl_t c;
    char name[32];
    test_params_paper(&p);
    assert_int_equal(ctl_init(&c, &p), CTL_OK);
    const unsigned n = ctl_record_columns(&c);
    assert_int_equal(n, 14U + 9U + 1U);
    assert_true(n <= CTL_RECORD_MAX_COLUMNS);
    assert_true(ctl_record_name(&c, 0U, name, sizeof name));
    assert_string_equal(name, "t");
    assert_true(ctl_record_name(&c, 11U, name, sizeof name));
    assert_string_equal(name, "theta_f_0");
    assert_true(ctl_record_name(&c, 20U, name, sizeof name));
    assert_string_equal(name, "theta_g_0");
    assert_true(ctl_record_name(&c, n - 1U, name, sizeof name));
    assert_string_equal(name, "rejected");
    assert_false(ctl_record_name(&c, n, name, sizeof name));

    const float x[2] = {0.1f, 0.2f};
    const float yd[3] = {0.0f, 0.0f, 0.0f};
    ctl_output_t o;
    double v[CTL_RECORD_MAX_COLUMNS];
    assert_int_equal(ctl_step(&c, 2500U, x, yd, &o), CTL_OK);
    assert_int_equal(ctl_record_values(&c, 0.0025, &o, v), n);
    assert_near(v[0], 0.0025, 0.0);
    assert_near(v[1], o.u, 0.0);
    assert_near(v[5], o.s, 0.0);
    assert_near(v[20], c.theta_g[0], 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(names_and_values_line_up),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
