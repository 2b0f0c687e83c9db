/** @file rbf.c @brief Gaussian RBF regressors, see rbf.h. */
#include "rbf.h"

#include <math.h>

unsigned rbf_size(const rbf_net_t *net)
{
    return (unsigned)net->n_neurons + 1U;
}

/* xi(x) = (R_1(x) ... R_H(x) 1)^T, (3)-(5) */
void rbf_regressor(const rbf_net_t *net, const float x[], float xi[])
{
    const unsigned h = net->n_neurons;
    for (unsigned i = 0U; i < h; i++) {
        float r2 = 0.0f;
        for (unsigned j = 0U; j < (unsigned)net->n_inputs; j++) {
            const float z = (x[j] - net->centre[i][j]) * net->inv_width[i][j];
            r2 += z * z;
        }
        xi[i] = expf(-r2);
    }
    xi[h] = 1.0f;
}

/* r(x) = theta^T xi(x), (5) */
float rbf_dot(const float theta[], const float xi[], unsigned size)
{
    float acc = 0.0f;
    for (unsigned i = 0U; i < size; i++) {
        acc += theta[i] * xi[i];
    }
    return acc;
}
