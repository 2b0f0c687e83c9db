/** @file test_projection.c @brief Every branch of the smooth projection (11) and the clamp. */
#include "test_common.h"

#include "projection.h"

static const float a = -1.0f;
static const float b = 2.0f;
static const float delta = 0.5f;

static void inside_the_box_is_the_plain_gradient(void **state)
{
    (void)state;
    assert_near(smooth_projection(0.0f, 3.0f, a, b, delta), 3.0f, 0.0f);
    assert_near(smooth_projection(0.0f, -3.0f, a, b, delta), -3.0f, 0.0f);
    assert_near(smooth_projection(a, -3.0f, a, b, delta), -3.0f, 0.0f); /* on the edge */
    assert_near(smooth_projection(b, 3.0f, a, b, delta), 3.0f, 0.0f);
}

static void above_the_box_moving_back_is_the_plain_gradient(void **state)
{
    (void)state;
    assert_near(smooth_projection(2.2f, -3.0f, a, b, delta), -3.0f, 0.0f);
    assert_near(smooth_projection(2.2f, 0.0f, a, b, delta), 0.0f, 0.0f);
}

static void below_the_box_moving_back_is_the_plain_gradient(void **state)
{
    (void)state;
    assert_near(smooth_projection(-1.2f, 3.0f, a, b, delta), 3.0f, 0.0f);
    assert_near(smooth_projection(-1.2f, 0.0f, a, b, delta), 0.0f, 0.0f);
}

static void above_the_box_moving_out_is_scaled_down(void **state)
{
    (void)state;
    /* theta = b + 0.2: factor 1 + (b - theta)/delta = 1 - 0.4 = 0.6 */
    assert_near(smooth_projection(2.2f, 3.0f, a, b, delta), 1.8f, 1e-5f);
    /* at the outer edge b + delta the rate outwards is zero */
    assert_near(smooth_projection(2.5f, 3.0f, a, b, delta), 0.0f, 1e-6f);
}

static void below_the_box_moving_out_is_scaled_down(void **state)
{
    (void)state;
    /* theta = a - 0.1: factor 1 + (theta - a)/delta = 0.8 */
    assert_near(smooth_projection(-1.1f, -3.0f, a, b, delta), -2.4f, 1e-5f);
    assert_near(smooth_projection(-1.5f, -3.0f, a, b, delta), 0.0f, 1e-6f);
}

static void euler_step_clamps_and_counts(void **state)
{
    (void)state;
    float th[3] = {0.0f, 1.9f, -0.9f};
    const float tau[3] = {1.0f, 1e6f, -1e6f};
    const float lo[3] = {a, a, a};
    const float hi[3] = {b, b, b};
    const unsigned clamps = projection_euler_step(th, tau, lo, hi, delta, 3U, 0.001f);
    assert_int_equal(clamps, 2);
    assert_near(th[0], 0.001f, 1e-7f);
    assert_near(th[1], b + delta, 0.0f);
    assert_near(th[2], a - delta, 0.0f);
}

static void small_steps_need_no_clamp(void **state)
{
    (void)state;
    /* Ts gamma |tau| <= delta: the design check of control-law.md; no clamp may happen. */
    float th[1] = {b};
    const float tau[1] = {400.0f};
    const float lo[1] = {a};
    const float hi[1] = {b};
    unsigned clamps = 0U;
    for (unsigned k = 0U; k < 100000U; k++) {
        clamps += projection_euler_step(th, tau, lo, hi, delta, 1U, 0.001f);
    }
    assert_int_equal(clamps, 0);
    assert_true(th[0] <= b + delta);
    assert_true(th[0] > b);
}

static void stays_in_omega_delta_over_long_random_sequences(void **state)
{
    (void)state;
    uint32_t rng = 12345U;
    float th[8];
    float tau[8];
    float lo[8];
    float hi[8];
    unsigned clamps = 0U;
    for (unsigned i = 0U; i < 8U; i++) {
        lo[i] = test_rand_uniform(&rng, -10.0f, 0.0f);
        hi[i] = lo[i] + test_rand_uniform(&rng, 0.0f, 10.0f);
        th[i] = 0.5f * (lo[i] + hi[i]);
    }
    for (unsigned k = 0U; k < 200000U; k++) {
        for (unsigned i = 0U; i < 8U; i++) {
            /* large steps: up to 20 delta per step, biased outwards half of the time */
            const float bias = ((k / 1000U) % 2U == 0U) ? 5000.0f : -5000.0f;
            tau[i] = bias + test_rand_uniform(&rng, -10000.0f, 10000.0f);
        }
        clamps += projection_euler_step(th, tau, lo, hi, delta, 8U, 0.001f);
        for (unsigned i = 0U; i < 8U; i++) {
            if (!((th[i] >= lo[i] - delta) && (th[i] <= hi[i] + delta))) {
                fail_msg("step %u: theta[%u] = %g left [%g, %g]", k, i, (double)th[i],
                         (double)(lo[i] - delta), (double)(hi[i] + delta));
            }
        }
    }
    assert_true(clamps > 0U); /* the steps were large enough to need the safety net */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(inside_the_box_is_the_plain_gradient),
        cmocka_unit_test(above_the_box_moving_back_is_the_plain_gradient),
        cmocka_unit_test(below_the_box_moving_back_is_the_plain_gradient),
        cmocka_unit_test(above_the_box_moving_out_is_scaled_down),
        cmocka_unit_test(below_the_box_moving_out_is_scaled_down),
        cmocka_unit_test(euler_step_clamps_and_counts),
        cmocka_unit_test(small_steps_need_no_clamp),
        cmocka_unit_test(stays_in_omega_delta_over_long_random_sequences),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
