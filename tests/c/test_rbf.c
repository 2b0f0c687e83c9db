/** @file test_rbf.c @brief Gaussian regressors (3)-(5) against hand-computed values. */
#include "test_common.h"

#include "rbf.h"

static void gaussian_values_and_bias(void **state)
{
    (void)state;
    rbf_net_t net;
    float xi[3];
    const float x[2] = {1.0f, -1.0f};
    memset(&net, 0, sizeof net);
    net.n_inputs = 2U;
    net.n_neurons = 2U;
    net.centre[0][0] = 1.0f; /* at the input: R = 1 */
    net.centre[0][1] = -1.0f;
    net.inv_width[0][0] = 1.0f;
    net.inv_width[0][1] = 1.0f;
    net.centre[1][0] = 0.0f; /* z = (1/0.5, -1/2) = (2, -0.5): R = exp(-4.25) */
    net.centre[1][1] = 0.0f;
    net.inv_width[1][0] = 2.0f;
    net.inv_width[1][1] = 0.5f;
    assert_int_equal(rbf_size(&net), 3);
    rbf_regressor(&net, x, xi);
    assert_near(xi[0], 1.0f, 0.0f);
    assert_near(xi[1], exp(-4.25), 1e-7);
    assert_near(xi[2], 1.0f, 0.0f);
}

static void bias_only_network(void **state)
{
    (void)state;
    rbf_net_t net;
    float xi[1] = {0.0f};
    const float x[2] = {3.0f, 4.0f};
    memset(&net, 0, sizeof net);
    net.n_inputs = 2U;
    assert_int_equal(rbf_size(&net), 1);
    rbf_regressor(&net, x, xi);
    assert_near(xi[0], 1.0f, 0.0f);
}

static void far_inputs_give_zero_not_nan(void **state)
{
    (void)state;
    rbf_net_t net;
    float xi[2];
    const float x[1] = {1e30f};
    memset(&net, 0, sizeof net);
    net.n_inputs = 1U;
    net.n_neurons = 1U;
    net.inv_width[0][0] = 1.0f;
    rbf_regressor(&net, x, xi);
    assert_near(xi[0], 0.0f, 0.0f);
    assert_true(!isnan(xi[0]));
}

static void dot_product(void **state)
{
    (void)state;
    const float th[3] = {2.0f, -1.0f, 0.5f};
    const float xi[3] = {0.5f, 0.25f, 1.0f};
    assert_near(rbf_dot(th, xi, 3U), 1.25f, 1e-7f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gaussian_values_and_bias),
        cmocka_unit_test(bias_only_network),
        cmocka_unit_test(far_inputs_give_zero_not_nan),
        cmocka_unit_test(dot_product),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
