/**
 * @file ctl_chunk.c
 * @brief A campaign chunk's closed loops in one C call per block of periods: the batch's
 *        controllers (ctl_batch.c), the plant file's f and g compiled to C (passed as a
 *        function), RK4 with u held, the disturbance and the campaign's metrics. Host-side
 *        shim (part of libctl_sil.so), not firmware.
 *
 * Python draws each run's noise for a block of periods (the very streams of a one-run SIL)
 * and calls sil_chunk_advance once per block; nothing runs in Python per period. The runs
 * are stepped run-major inside a block: one run's controller and plant stay in cache for
 * the whole block.
 *
 * Every operation is host_sim.sil.batch's _VectorPlant and run_batch's, in the same order,
 * in double precision, so a chunk gives the numpy batch's (and the one-run SIL's) results
 * bit for bit where f and g take the same libm calls (the plant code is generated from the
 * one-run SIL's own Python printing of f and g: host_sim.plant.compiled). Build without
 * -ffast-math and without FP contraction.
 */
#include <math.h>
#include <stddef.h>

#include "ctl_batch.h"

/** The plant file's f(x, p) and g(x, p) at state x (n values) and parameters p. */
typedef void (*sil_plant_fg_t)(const double *x, const double *p, double *f, double *g);

/** What a chunk's plants and metrics need; arrays are owned by the caller and outlive it. */
typedef struct {
    unsigned n;              /**< plant order, the controller's */
    unsigned n_par;          /**< parameters per run */
    unsigned substeps;       /**< RK4 steps per control period, >= 1 */
    unsigned n_sines;        /**< disturbance sines */
    unsigned n_pulses;       /**< disturbance pulses */
    unsigned long long ts_us; /**< control period, us */
    double ts;               /**< control period, s */
    double transient_s;      /**< metrics from this time on */
    double u_min, u_max;     /**< the actuator range (limited share) */
    const double *par;       /**< count x n_par, run-major */
    const double *bias;      /**< count: bias per run */
    const double *sine_amp;  /**< n_sines x count */
    const double *sine_w;    /**< n_sines, rad/s */
    const double *sine_ph;   /**< n_sines, rad */
    const double *pulse_t;   /**< n_pulses x 3: start, end, rise (s) */
    const double *pulse_amp; /**< n_pulses x count */
    double *x;               /**< count x n: each run's state, updated */
    double *peak_s;          /**< count: max |S| at t >= transient (NaN: diverged) */
    double *sum_e2;          /**< count: sum of e^2 at t >= transient */
    long long *limited;      /**< count: periods with u at a limit */
    sil_plant_fg_t fg;
} sil_chunk_t;

#define SIL_CHUNK_BLOCK 1024U /**< periods per call at most */

int sil_chunk_advance(void *h, const sil_chunk_t *c, unsigned long long k0, unsigned m,
                      const double *d, const double *v);

/* d(t) of run r from base = bias + noise: _VectorPlant.disturbance's order of sums. */
static double disturbance(const sil_chunk_t *c, size_t count, size_t r, double t, double base)
{
    double d = base;
    for (unsigned i = 0U; i < c->n_sines; i++) {
        d = d + c->sine_amp[(size_t)i * count + r] * sin(c->sine_w[i] * t + c->sine_ph[i]);
    }
    for (unsigned i = 0U; i < c->n_pulses; i++) {
        const double start = c->pulse_t[3U * i];
        const double end = c->pulse_t[3U * i + 1U];
        const double rise = c->pulse_t[3U * i + 2U];
        const double amp = c->pulse_amp[(size_t)i * count + r];
        if ((start <= t) && (t < end)) {
            if (rise <= 0.0) {
                d = d + amp;
            } else {
                double ramp = (t - start) / rise; /* Python's min(a, b, 1.0): the first least */
                const double down = (end - t) / rise;
                if (down < ramp) {
                    ramp = down;
                }
                if (1.0 < ramp) {
                    ramp = 1.0;
                }
                d = d + amp * ramp;
            }
        }
    }
    return d;
}

/* d(tt) within one period, the last time's value reused when tt is that time exactly (a
 * sub-step's end is often bit for bit the next one's start: two thirds of them at Ts = 1 ms,
 * 4 sub-steps): the numpy batch's cache of d by time, so the same values, fewer sin(). */
typedef struct {
    double t;
    double d;
    int valid;
} d_cache_t;

static double d_at(const sil_chunk_t *c, size_t count, size_t r, double tt, double base,
                   d_cache_t *k)
{
    const int same = k->valid && !(k->t < tt) && !(k->t > tt); /* k->t == tt: times are finite */
    if (!same) {
        k->d = disturbance(c, count, r, tt, base);
        k->t = tt;
        k->valid = 1;
    }
    return k->d;
}

/* x_n' = f + g u + d (and x_j' = x_{j+1}): PhaseVariablePlant.derivative. */
static void derivative(const sil_chunk_t *c, const double *p, const double *x, double u,
                       double d, double *dx)
{
    double f;
    double g;
    c->fg(x, p, &f, &g);
    for (unsigned j = 0U; j + 1U < c->n; j++) {
        dx[j] = x[j + 1U];
    }
    dx[c->n - 1U] = f + g * u + d;
}

/* One control period of RK4 with u held, from t: PhaseVariablePlant._rk4. */
static void period(const sil_chunk_t *c, size_t count, size_t r, double *xs, double u,
                   double t, double noise)
{
    const unsigned n = c->n;
    const double h = c->ts / (double)c->substeps;
    const double hh = 0.5 * h;
    const double h6 = h / 6.0;
    const double base = c->bias[r] + noise;
    const double *p = &c->par[r * c->n_par];
    double k1[CTL_MAX_ORDER], k2[CTL_MAX_ORDER], k3[CTL_MAX_ORDER], k4[CTL_MAX_ORDER];
    double x2[CTL_MAX_ORDER], x3[CTL_MAX_ORDER], x4[CTL_MAX_ORDER];
    d_cache_t last = {0.0, 0.0, 0};
    for (unsigned i = 0U; i < c->substeps; i++) {
        const double ti = t + (double)i * h;
        derivative(c, p, xs, u, d_at(c, count, r, ti, base, &last), k1);
        const double dm = disturbance(c, count, r, ti + hh, base);
        for (unsigned j = 0U; j < n; j++) {
            x2[j] = xs[j] + hh * k1[j];
        }
        derivative(c, p, x2, u, dm, k2);
        for (unsigned j = 0U; j < n; j++) {
            x3[j] = xs[j] + hh * k2[j];
        }
        derivative(c, p, x3, u, dm, k3);
        for (unsigned j = 0U; j < n; j++) {
            x4[j] = xs[j] + h * k3[j];
        }
        derivative(c, p, x4, u, d_at(c, count, r, ti + h, base, &last), k4);
        for (unsigned j = 0U; j < n; j++) {
            xs[j] = xs[j] + h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
}

/**
 * Periods k0 .. k0 + m - 1 of every run of the batch h. d: the process noise, count x m
 * (NULL: none); v: the measurement noise, count x m x n (NULL: none): run-major, as the
 * loop reads them (period-major, each run's values were a cache line apart). Per period and run:
 * the controller steps on the (noisy) state, the metrics take the true state and its
 * output, then the plant advances one period with u held. Returns the periods at
 * t >= transient among these m (the same for every run), or -1 for a bad argument (m
 * over SIL_CHUNK_BLOCK, another order than the controller's, no substeps or no plant).
 */
int sil_chunk_advance(void *h, const sil_chunk_t *c, unsigned long long k0, unsigned m,
                      const double *d, const double *v)
{
    batch_t *b = h;
    const size_t count = b->count;
    const unsigned n = c->n;
    static float shared[SIL_CHUNK_BLOCK][CTL_MAX_ORDER + 1];
    if ((m > SIL_CHUNK_BLOCK) || (n != b->run[0].ctl.p.order) || (c->substeps == 0U) ||
        (c->fg == NULL)) {
        return -1;
    }
    int after = 0;
    for (unsigned i = 0U; i < m; i++) {
        after += ((double)(k0 + i) * c->ts >= c->transient_s) ? 1 : 0;
        if (b->shared_ref) { /* one reference for all: once per period, not per run */
            reference_derivatives(&b->run[0].ref, (uint64_t)((k0 + i) * c->ts_us), n,
                                  shared[i]);
        }
    }
    for (size_t r = 0U; r < count; r++) {
        instance_t *run = &b->run[r];
        double *xs = &c->x[r * n];
        for (unsigned i = 0U; i < m; i++) {
            const unsigned long long k = k0 + i;
            const double t = (double)k * c->ts;
            float xf[CTL_MAX_ORDER];
            float own[CTL_MAX_ORDER + 1];
            const float *ydf = shared[i];
            ctl_output_t out;
            for (unsigned j = 0U; j < n; j++) {
                const double meas = (v != NULL) ? xs[j] + v[(r * m + i) * n + j] : xs[j];
                xf[j] = (float)meas;
            }
            if (!b->shared_ref) {
                reference_derivatives(&run->ref, (uint64_t)(k * c->ts_us), n, own);
                ydf = own;
            }
            (void)ctl_step(&run->ctl, (uint64_t)(k * c->ts_us), xf, ydf, &out);
            const double u = (double)out.u;
            if (t >= c->transient_s) {
                c->peak_s[r] = fmax(c->peak_s[r], fabs((double)out.s));
                for (unsigned j = 0U; j < n; j++) {
                    if (!isfinite(xs[j])) {
                        c->peak_s[r] = NAN; /* diverged: no peak */
                    }
                }
                const double e = xs[0] - (double)ydf[0];
                c->sum_e2[r] += e * e;
            }
            c->limited[r] += ((u >= c->u_max) || (u <= c->u_min)) ? 1 : 0;
            period(c, count, r, xs, u, t, (d != NULL) ? d[r * m + i] : 0.0);
        }
    }
    return after;
}
