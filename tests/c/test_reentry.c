/** @file test_reentry.c @brief Bumpless re-entry (reentry.c): the blend starts at the error
 *  and its derivatives, decays and ends; in the application, the first command after a stale
 *  fault moves at the slew limit and |S| stays near what it was before the fault. */
#include "test_app_common.h"

#include <stdio.h>

#include "reentry.h"

static void the_blend_starts_at_the_error_and_its_derivatives(void **state)
{
    (void)state;
    for (unsigned n = 1U; n <= (unsigned)CTL_MAX_ORDER; n++) {
        const float e[4] = {0.3f, -2.0f, 5.0f, -40.0f};
        reentry_t r;
        reentry_start(&r, n, 10.0f, 5000000U, e);
        float yd[5] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        reentry_apply(&r, 5000000U, n, yd);
        for (unsigned k = 0U; k < n; k++) {
            assert_near(yd[k], e[k], 1e-4f * fabsf(e[k]));
        }
        assert_true(r.active);
        /* it decays: 0.5 s later (5 / lambda) the value is a fraction of the start */
        float late[5] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        reentry_apply(&r, 5500000U, n, late);
        assert_true(fabsf(late[0]) < 0.3f * fabsf(e[0]) + 0.2f);
        /* and ends after 40 / lambda = 4 s, leaving the reference as it was */
        float after[5] = {1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
        reentry_apply(&r, 9000001U, n, after);
        assert_false(r.active);
        assert_near(after[0], 1.0f, 0.0f);
    }
}

static void a_clock_that_goes_back_ends_the_blend(void **state)
{
    (void)state;
    const float e[2] = {1.0f, 1.0f};
    reentry_t r;
    reentry_start(&r, 2U, 0.0f, 1000000U, e); /* lambda = 0: the rate is 1 1/s */
    assert_near(r.rate, 1.0f, 0.0f);
    float yd[3] = {0.0f, 0.0f, 0.0f};
    reentry_apply(&r, 999999U, 2U, yd);
    assert_false(r.active);
    assert_near(yd[0], 0.0f, 0.0f);
}

/* The paper's true plant (35) under the application, lockstep: 3 s controlled, then 150 ms
 * without samples while the plant goes on (the stale fault after 3 ticks, the safe output
 * at the slew limit, the reference moving on), then samples again. */
static void a_stale_fault_is_left_without_a_jump(void **state)
{
    (void)state;
    static app_t app;
    app_config_t cfg;
    test_app_config(&cfg, 1000U);
    cfg.ctl.slew_per_s = 2000.0f; /* 2 N per period */
    assert_int_equal(app_init(&app, &cfg), CTL_OK);
    double x1 = 0.0;
    double x2 = 0.5;
    float u = 0.0f;
    float peak_before = 0.0f;
    float peak_after = 0.0f;
    float plain_s = 0.0f;
    float step_at_reentry = 0.0f;
    uint8_t counter = 0U;
    for (uint32_t k = 0U; k < 6000U; k++) {
        const bool gap = (k >= 3000U) && (k < 3150U);
        const float u_before = u;
        if (!gap) {
            proto_frame_t f[3];
            counter++;
            proto_encode_plant_time(&f[0], counter, k * 1000U, 2U, 0U);
            proto_encode_plant_x(&f[1], 0U, counter, (float)x1);
            proto_encode_plant_x(&f[2], 1U, counter, (float)x2);
            for (unsigned i = 0U; i < 3U; i++) {
                (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
            }
        }
        app_tick(&app);
        proto_frame_t out[APP_MAX_TX];
        (void)app_take_tx(&app, out, APP_MAX_TX);
        u = app.u;
        if (k == 3150U) {
            /* S against the original reference, as the law would have seen it */
            const float t = 3.15f;
            plain_s = ((float)x2 - 0.5f * cosf(t)) + 10.0f * ((float)x1 - 0.5f * sinf(t));
            step_at_reentry = fabsf(u - u_before);
            assert_int_equal(app.recoveries, 1U);
        }
        if ((k >= 2000U) && (k < 3000U)) {
            peak_before = fmaxf(peak_before, fabsf(app.out.s));
        }
        if (k >= 3150U) {
            peak_after = fmaxf(peak_after, fabsf(app.out.s));
        }
        for (unsigned sub = 0U; sub < 10U; sub++) { /* (35): m = 0.1, b = 0.5, k0 = 0.05 */
            const double acc = -(0.5 * x2 * fabs(x2) + 0.05 * x1 + 5.0 * x1 * x1 * x1) / 0.1 +
                               10.0 * (double)u;
            x1 += 0.0001 * x2;
            x2 += 0.0001 * acc;
        }
    }
    printf("re-entry: |S| without the blend %.3g, peak before %.3g, peak after %.3g, "
           "first step %.3g\n", (double)plain_s, (double)peak_before, (double)peak_after,
           (double)step_at_reentry);
    assert_int_equal(app.stale_faults, 1U);
    /* the gap let the error grow: against the original reference S is many S_LIM */
    assert_true(fabsf(plain_s) > 2.0f * cfg.ctl.s_lim);
    /* the first command after the fault moves at most one slew step */
    assert_true(step_at_reentry <= 2.0f + 1e-5f);
    /* the law's |S| after re-entry stays within 10 times its peak over the second before
     * the fault (2026-12-21: 7.0 times; without the blend it re-entered at 24.9 times, the
     * S above) and below S_LIM: the blend matches e and e', not the acceleration, so the
     * first periods carry a transient while the command slews from the safe output's */
    assert_true(peak_after <= 10.0f * peak_before);
    assert_true(peak_after < cfg.ctl.s_lim);
    assert_true(peak_after < 0.5f * fabsf(plain_s));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_blend_starts_at_the_error_and_its_derivatives),
        cmocka_unit_test(a_clock_that_goes_back_ends_the_blend),
        cmocka_unit_test(a_stale_fault_is_left_without_a_jump),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
