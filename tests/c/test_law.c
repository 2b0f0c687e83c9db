/** @file test_law.c @brief u_c (18), u_sw (19), C (20)-(21) and the switched law (16). */
#include "test_common.h"

#include <float.h>

#include "law.h"

static void correction_vector_keeps_denominator_above_g_m(void **state)
{
    (void)state;
    uint32_t rng = 99U;
    const float g_m = 0.05f;
    for (unsigned k = 0U; k < 100000U; k++) {
        float th[6];
        float xi[6];
        float c[6];
        for (unsigned i = 0U; i < 6U; i++) {
            /* boxes of one sign, away from zero (A7): positive or negative */
            const float mag = test_rand_uniform(&rng, 0.01f, 20.0f);
            th[i] = ((k + i) % 3U == 0U) ? -mag : mag;
            xi[i] = (i == 5U) ? 1.0f : test_rand_uniform(&rng, 0.0f, 1.0f);
        }
        correction_vector(th, xi, g_m, 6U, c);
        for (unsigned i = 0U; i < 6U; i++) {
            /* >= g_m up to the rounding of (g_m - theta xi) / theta: a few ulps of |theta xi| */
            const float term = th[i] * (xi[i] + c[i]);
            const float tol = 4.0f * FLT_EPSILON * (fabsf(th[i] * xi[i]) + g_m);
            if (!(term >= g_m - tol)) {
                fail_msg("k %u: theta %g xi %g C %g gives term %g < g_m", k, (double)th[i],
                         (double)xi[i], (double)c[i], (double)term);
            }
        }
        assert_true(control_denominator(th, xi, g_m, 6U) >= g_m);
    }
}

/* Property: den >= g_m exactly, for random g boxes of either sign (A7), estimates anywhere in
 * Omega_delta, Gaussian regressors in [0, 1] and a bias, and g_m down to 1e-8. Summed as
 * theta_gi (xi_gi + C_i), the g box [-2, -0.5] with g_m = 1e-8 gave den = 0, and |theta_g| up
 * to 100 with g_m = 1e-6 gave den <= 0 in about 10% of the states. */
static void denominator_is_at_least_g_m_for_any_box_and_state(void **state)
{
    (void)state;
    uint32_t rng = 2024U;
    unsigned old_form_failures = 0U;
    for (unsigned k = 0U; k < 200000U; k++) {
        const unsigned count = 1U + (k % CTL_MAX_THETA);
        const float g_m = powf(10.0f, test_rand_uniform(&rng, -8.0f, 0.0f));
        float th[CTL_MAX_THETA];
        float xi[CTL_MAX_THETA];
        float c[CTL_MAX_THETA];
        for (unsigned i = 0U; i < count; i++) {
            const float lo = test_rand_uniform(&rng, 1e-3f, 100.0f);
            const float hi = lo + test_rand_uniform(&rng, 0.0f, 100.0f - lo);
            const float mag = test_rand_uniform(&rng, lo, hi);
            th[i] = (test_rand_uniform(&rng, 0.0f, 1.0f) < 0.5f) ? -mag : mag;
            xi[i] = (i + 1U == count) ? 1.0f : expf(-test_rand_uniform(&rng, 0.0f, 20.0f));
        }
        correction_vector(th, xi, g_m, count, c);
        const float den = control_denominator(th, xi, g_m, count);
        if (!(den >= g_m)) {
            fail_msg("case %u: den %g < g_m %g", k, (double)den, (double)g_m);
        }
        float old_form = 0.0f;
        for (unsigned i = 0U; i < count; i++) {
            old_form += th[i] * (xi[i] + c[i]);
        }
        old_form_failures += (old_form >= g_m) ? 0U : 1U;
    }
    /* the cases drawn do reach the cancellation the old evaluation suffered from */
    assert_true(old_form_failures > 1000U);
}

static void denominator_of_a_negative_box_with_tiny_g_m(void **state)
{
    (void)state;
    const float th[1] = {-2.0f};
    const float xi[1] = {1.0f};
    float c[1];
    correction_vector(th, xi, 1e-8f, 1U, c);
    assert_true(control_denominator(th, xi, 1e-8f, 1U) >= 1e-8f);
    assert_near(control_denominator(th, xi, 1e-8f, 1U), 1e-8f, 0.0f);
}

static void discrete_switching_aims_back_inside_within_the_amplitude(void **state)
{
    (void)state;
    bool active = true;
    /* predicted inside the aim: nothing */
    assert_near(discrete_switching(0.08f, 0.091f, 0.001f, 13.75f, 100.0f, &active), 0.0f, 0.0f);
    assert_false(active);
    /* outside: back to the aim in one period with the g bound, against the sign of pred */
    float u = discrete_switching(0.15f, 0.091f, 0.001f, 13.75f, 100.0f, &active);
    assert_true(active);
    assert_near(u, -(0.15f - 0.091f) / (0.001f * 13.75f), 1e-4f);
    u = discrete_switching(-0.15f, 0.091f, 0.001f, 13.75f, 100.0f, &active);
    assert_near(u, (0.15f - 0.091f) / (0.001f * 13.75f), 1e-4f);
    /* never more than the amplitude of (19) */
    u = discrete_switching(5.0f, 0.091f, 0.001f, 13.75f, 100.0f, &active);
    assert_near(u, -100.0f, 0.0f);
    /* the mismatch: measured rate less what the model and the extra command explain */
    assert_near(mismatch_estimate(0.12f, 0.1f, -2.0f, -1.0f, 10.0f, 0.001f),
                (0.02f / 0.001f) - (-2.0f - 10.0f), 1e-3f);
    assert_near(predicted_metric(0.1f, -2.0f, 30.0f, 0.001f), 0.1f + 0.001f * 28.0f, 1e-7f);
    assert_near(switching_amplitude(-2.0f, 540.0f, 13.75f, 0.01f, 1e-4f, 0.05f),
                (0.01f * 540.0f + 1e-4f * 13.75f * 2.0f) / 0.05f, 1e-3f);
}

static void correction_is_zero_when_the_term_is_large(void **state)
{
    (void)state;
    const float th[2] = {2.0f, 0.01f};
    const float xi[2] = {1.0f, 1.0f};
    float c[2];
    correction_vector(th, xi, 0.05f, 2U, c);
    assert_near(c[0], 0.0f, 0.0f);                    /* 2 > g_m: rho = 0 */
    assert_near(c[1], (0.05f - 0.01f) / 0.01f, 1e-5f); /* rho = 1 */
    /* rho = 1 also at equality (21) */
    const float th_eq[1] = {0.05f};
    correction_vector(th_eq, xi, 0.05f, 1U, c);
    assert_near(c[0], 0.0f, 1e-7f);
}

static void adaptive_control_formula(void **state)
{
    (void)state;
    /* u_c = (-f - K_S S - kte + yd_n - D sat(S/Phi)) / den */
    /* S = 0.005 inside the layer: sat = 0.5 */
    const float u = adaptive_control(1.0f, 0.005f, 0.2f, 3.0f, 2.0f, 20.0f, 0.01f, 0.01f);
    assert_near(u, (-1.0 - 0.1 - 0.2 + 3.0 - 0.005) / 2.0, 1e-6);
    /* S outside: sat = -1 */
    const float u2 = adaptive_control(0.0f, -0.5f, 0.0f, 0.0f, 0.5f, 20.0f, 0.01f, 0.01f);
    assert_near(u2, (10.0 + 0.01) / 0.5, 1e-4);
}

static void switching_term_formula_and_sign(void **state)
{
    (void)state;
    const float lower[3] = {-4.0f, 1.0f, -0.5f};
    const float upper[3] = {3.0f, 5.0f, 0.25f};
    const float sum = parameter_bound_sum(lower, upper, 3U); /* 4 + 5 + 0.5 */
    assert_near(sum, 9.5f, 1e-6f);
    /* (D_f sum_f + D_g sum_g |u_c|) / g_m = (0.01*9.5 + 1e-4*10*2) / 0.05 = 1.94 */
    assert_near(switching_control(-2.0f, 0.5f, 0.01f, 9.5f, 10.0f, 0.01f, 1e-4f, 0.05f), -1.94f,
                1e-5f);
    assert_near(switching_control(2.0f, -0.5f, 0.01f, 9.5f, 10.0f, 0.01f, 1e-4f, 0.05f), 1.94f,
                1e-5f);
}

static void switching_only_above_s_lim(void **state)
{
    (void)state;
    bool on = true;
    const float s_lim = 0.1f;
    assert_near(switched_control(1.0f, -5.0f, 0.05f, s_lim, true, &on), 1.0f, 0.0f);
    assert_false(on);
    assert_near(switched_control(1.0f, -5.0f, s_lim, s_lim, true, &on), 1.0f, 0.0f);
    assert_false(on); /* strictly above, (16) */
    assert_near(switched_control(1.0f, -5.0f, nextafterf(s_lim, 1.0f), s_lim, true, &on), -4.0f,
                0.0f);
    assert_true(on);
    assert_near(switched_control(1.0f, 5.0f, -0.2f, s_lim, true, &on), 6.0f, 0.0f);
    assert_true(on);
    assert_near(switched_control(1.0f, 5.0f, -0.2f, s_lim, false, &on), 1.0f, 0.0f);
    assert_false(on); /* disabled */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(correction_vector_keeps_denominator_above_g_m),
        cmocka_unit_test(denominator_is_at_least_g_m_for_any_box_and_state),
        cmocka_unit_test(denominator_of_a_negative_box_with_tiny_g_m),
        cmocka_unit_test(discrete_switching_aims_back_inside_within_the_amplitude),
        cmocka_unit_test(correction_is_zero_when_the_term_is_large),
        cmocka_unit_test(adaptive_control_formula),
        cmocka_unit_test(switching_term_formula_and_sign),
        cmocka_unit_test(switching_only_above_s_lim),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
