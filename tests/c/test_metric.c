/** @file test_metric.c @brief S, k^T e for n = 1..4 against hand-computed values; S_Delta. */
#include "test_common.h"

#include "metric.h"

#define HALF_PI 1.5707963267948966

/* e = (e, e', e'', e''') = (0.3, -0.2, 0.5, 1.5), lambda = 2 */
static const float x_in[4] = {1.3f, -0.2f, 0.5f, 1.5f};
static const float yd_in[5] = {1.0f, 0.0f, 0.0f, 0.0f, 7.0f};

static void errors_are_state_minus_reference(void **state)
{
    (void)state;
    metric_coeffs_t m;
    float e[4];
    metric_coeffs_init(&m, 4U, 2.0f);
    tracking_errors(&m, x_in, yd_in, e);
    assert_near(e[0], 0.3f, 1e-6f);
    assert_near(e[1], -0.2f, 0.0f);
    assert_near(e[2], 0.5f, 0.0f);
    assert_near(e[3], 1.5f, 0.0f);
}

static void metric_for_orders_1_to_4(void **state)
{
    (void)state;
    const float e[4] = {0.3f, -0.2f, 0.5f, 1.5f};
    metric_coeffs_t m;
    /* n = 1: S = e, k^T e = 0 */
    metric_coeffs_init(&m, 1U, 2.0f);
    assert_near(tracking_metric(&m, e), 0.3f, 1e-6f);
    assert_near(metric_kte(&m, e), 0.0f, 0.0f);
    /* n = 2: S = e' + 2 e = -0.2 + 0.6 = 0.4; k^T e = 2 e' = -0.4 */
    metric_coeffs_init(&m, 2U, 2.0f);
    assert_near(tracking_metric(&m, e), 0.4f, 1e-6f);
    assert_near(metric_kte(&m, e), -0.4f, 1e-6f);
    /* n = 3: S = e'' + 4 e' + 4 e = 0.5 - 0.8 + 1.2 = 0.9; k^T e = 4 e'' + 4 e' = 2 - 0.8 = 1.2 */
    metric_coeffs_init(&m, 3U, 2.0f);
    assert_near(tracking_metric(&m, e), 0.9f, 1e-6f);
    assert_near(metric_kte(&m, e), 1.2f, 1e-6f);
    /* n = 4: S = e''' + 6 e'' + 12 e' + 8 e = 1.5 + 3 - 2.4 + 2.4 = 4.5;
     * k^T e = 6 e''' + 12 e'' + 8 e' = 9 + 6 - 1.6 = 13.4 */
    metric_coeffs_init(&m, 4U, 2.0f);
    assert_near(tracking_metric(&m, e), 4.5f, 1e-5f);
    assert_near(metric_kte(&m, e), 13.4f, 1e-5f);
}

static void kte_is_the_derivative_of_s_less_the_top_error(void **state)
{
    (void)state;
    /* S' = e^(n) + k^T e: check with e^(i) of e(t) = sin(t) for n = 3, lambda = 1.5 */
    metric_coeffs_t m;
    const double t = 0.7;
    const double h = 1e-4;
    metric_coeffs_init(&m, 3U, 1.5f);
    float e0[3];
    float e1[3];
    float e2[3];
    for (unsigned i = 0U; i < 3U; i++) {
        e0[i] = (float)sin(t + (double)i * HALF_PI);
        e1[i] = (float)sin(t - h + (double)i * HALF_PI);
        e2[i] = (float)sin(t + h + (double)i * HALF_PI);
    }
    const double ds = ((double)tracking_metric(&m, e2) - (double)tracking_metric(&m, e1)) / (2.0 * h);
    const double e3 = sin(t + 3.0 * HALF_PI);
    assert_near(ds, e3 + (double)metric_kte(&m, e0), 2e-3);
}

static void boundary_layer_at_and_around_the_edges(void **state)
{
    (void)state;
    const float phi = 0.01f;
    assert_near(boundary_layer_metric(0.0f, phi), 0.0f, 0.0f);
    assert_near(boundary_layer_metric(0.005f, phi), 0.0f, 1e-9f);
    assert_near(boundary_layer_metric(-0.005f, phi), 0.0f, 1e-9f);
    assert_near(boundary_layer_metric(phi, phi), 0.0f, 1e-9f);
    assert_near(boundary_layer_metric(-phi, phi), 0.0f, 1e-9f);
    assert_near(boundary_layer_metric(nextafterf(phi, 0.0f), phi), 0.0f, 1e-9f);
    /* just outside: S_Delta = S - Phi */
    assert_near(boundary_layer_metric(0.0101f, phi), 0.0001f, 1e-8f);
    assert_near(boundary_layer_metric(-0.0101f, phi), -0.0001f, 1e-8f);
    assert_near(boundary_layer_metric(0.5f, phi), 0.49f, 1e-7f);
    assert_near(boundary_layer_metric(-0.5f, phi), -0.49f, 1e-7f);
    assert_true(boundary_layer_metric(nextafterf(phi, 1.0f), phi) >= 0.0f);
}

/* a == b for finite floats, without -Wfloat-equal's complaint */
static bool same(float a, float b)
{
    return !((a < b) || (a > b));
}

/* Inside the layer S_Delta is exactly 0, not rounding noise: as s - phi (s/phi) it was
 * +-4.7e-10 in 36 of 10,756 in-layer steps of the nominal case, and theta moved by it. */
static void boundary_layer_is_exactly_zero_inside(void **state)
{
    (void)state;
    uint32_t rng = 5U;
    unsigned was_noisy = 0U;
    for (unsigned k = 0U; k < 100000U; k++) {
        const float phi = powf(10.0f, test_rand_uniform(&rng, -6.0f, 1.0f));
        /* anywhere in the layer, moved a few ulps towards 0 so that S is not a product
         * phi * u (for which phi * (S/phi) happens to give S back); half the draws at the
         * layer's edges */
        float s = ((k % 2U) == 1U) ? phi : (phi * test_rand_uniform(&rng, -1.0f, 1.0f));
        s = ((k % 4U) == 1U) ? -s : s;
        for (unsigned u = (unsigned)test_rand_uniform(&rng, 1.0f, 4.0f); u > 0U; u--) {
            s = nextafterf(s, 0.0f);
        }
        const float sd = boundary_layer_metric(s, phi);
        if (!same(sd, 0.0f)) {
            fail_msg("S = %.9g, Phi = %.9g: S_Delta = %.3g, not 0", (double)s, (double)phi,
                     (double)sd);
        }
        const float q = fmaxf(-1.0f, fminf(1.0f, s / phi));
        was_noisy += same(s - phi * q, 0.0f) ? 0U : 1U;
        const float out = phi * test_rand_uniform(&rng, 1.0f, 100.0f);
        assert_true(same(boundary_layer_metric(out, phi), out - phi));
        assert_true(same(boundary_layer_metric(-out, phi), -out + phi));
    }
    assert_true(was_noisy > 0U); /* the old form was not exact on these draws */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(errors_are_state_minus_reference),
        cmocka_unit_test(metric_for_orders_1_to_4),
        cmocka_unit_test(kte_is_the_derivative_of_s_less_the_top_error),
        cmocka_unit_test(boundary_layer_at_and_around_the_edges),
        cmocka_unit_test(boundary_layer_is_exactly_zero_inside),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
