/** @file law.c @brief Control law of Theorem 1, see law.h. */
#include "law.h"

#include <math.h>

#include "ctl_math.h"

/* C(theta_g, x)_i = rho_i (g_m - theta_gi xi_gi) / theta_gi, (20)-(21) */
void correction_vector(const float theta_g[], const float xi_g[], float g_m, unsigned count,
                       float c[])
{
    for (unsigned i = 0U; i < count; i++) {
        const float term = theta_g[i] * xi_g[i];
        c[i] = (term <= g_m) ? ((g_m - term) / theta_g[i]) : 0.0f;
    }
}

/* theta_g^T (xi_g + C), the denominator of (18). Each corrected term theta_gi (xi_gi + C_i)
 * equals g_m exactly, so it is summed as g_m: computed as theta_gi (xi_gi + C_i) in float, the
 * cancellation in xi_gi + C_i can make it 0 or negative. */
float control_denominator(const float theta_g[], const float xi_g[], float g_m, unsigned count)
{
    float den = 0.0f;
    for (unsigned i = 0U; i < count; i++) {
        const float term = theta_g[i] * xi_g[i];
        den += (term > g_m) ? term : g_m;
    }
    return den;
}

/* u_c, (18) */
float adaptive_control(float f_hat, float s, float kte, float yd_n, float den, float k_s,
                       float d_bound, float phi)
{
    const float num = -f_hat - k_s * s - kte + yd_n - d_bound * ctl_sat(s / phi);
    return num / den;
}

/* sum_i max(|a_i|, |b_i|), the bound on |theta_i| used in (19) */
float parameter_bound_sum(const float lower[], const float upper[], unsigned count)
{
    float sum = 0.0f;
    for (unsigned i = 0U; i < count; i++) {
        sum += fmaxf(fabsf(lower[i]), fabsf(upper[i]));
    }
    return sum;
}

/* the amplitude of u_sw, (19) */
float switching_amplitude(float u_c, float sum_mf, float sum_mg, float d_f, float d_g,
                          float g_m)
{
    return (d_f * sum_mf + d_g * sum_mg * fabsf(u_c)) / g_m;
}

/* u_sw, (19) */
float switching_control(float u_c, float s, float phi, float sum_mf, float sum_mg, float d_f,
                        float d_g, float g_m)
{
    return -switching_amplitude(u_c, sum_mf, sum_mg, d_f, d_g, g_m) * ctl_sat(s / phi);
}

/* delta, the rate of S the model missed over the last period (discrete mode) */
float mismatch_estimate(float s, float s_prev, float model_prev, float v_prev, float g_hi,
                        float ts_s)
{
    return (s - s_prev) / ts_s - (model_prev + g_hi * v_prev);
}

/* S(k+1) under u_c alone (discrete mode) */
float predicted_metric(float s, float model, float delta, float ts_s)
{
    return s + ts_s * (model + delta);
}

/* discrete-time switching action: back to the aim in one period, bounded by (19) */
float discrete_switching(float pred, float aim, float ts_s, float g_hi, float amplitude,
                         bool *active)
{
    const float excess = fabsf(pred) - aim;
    *active = excess > 0.0f;
    const float mag = *active ? fminf(excess / (ts_s * g_hi), amplitude) : 0.0f;
    return (pred > 0.0f) ? -mag : mag;
}

/* u = u_c + {|S| > S_LIM} u_sw, (16) */
float switched_control(float u_c, float u_sw, float s, float s_lim, bool enabled, bool *active)
{
    *active = enabled && (fabsf(s) > s_lim);
    return *active ? (u_c + u_sw) : u_c;
}
