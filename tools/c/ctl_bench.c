/**
 * @file ctl_bench.c
 * @brief ctl_bench [--steps N] PARAMS.json: time ctl_step() on the host.
 *
 * Inputs are a deterministic tracking run (sine reference, state near it), so every branch
 * of the normal path runs. Prints ns per step; under valgrind --toggle-collect=ctl_step it
 * gives the instruction count per step. Figures are printed, never asserted.
 * ctl_bench --version prints the project's version (firmware/version.h), --help the usage.
 */
#define _POSIX_C_SOURCE 199309L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ctl.h"
#include "params_json.h"
#include "version.h"

static void usage(FILE *to)
{
    fprintf(to,
            "usage: ctl_bench [--steps N] PARAMS.json\n"
            "       ctl_bench --version | --help\n"
            "\n"
            "Times ctl_step() of the firmware's control core on this host, over a deterministic\n"
            "tracking run (sine reference, state near it), and prints ns per step.\n"
            "\n"
            "  PARAMS.json    controller configuration (format rbfctl-params/1)\n"
            "  --steps N      control periods to time, 1..1000000000 (2000000)\n"
            "  -V, --version  print the version and exit\n"
            "  -h, --help     print this and exit\n"
            "\n"
            "Exit status: 0 ok, 1 bad PARAMS.json, 2 bad usage.\n");
}

static double now_s(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

#define TABLE 20000U /* one 20 s run at 1 kHz of precomputed inputs, cycled */

static float tab_x[TABLE][CTL_MAX_ORDER];
static float tab_yd[TABLE][CTL_MAX_ORDER + 1];

/* Inputs are computed before timing, so the figure is the controller's alone. */
static void make_inputs(unsigned n, double ts)
{
    for (unsigned k = 0U; k < TABLE; k++) {
        const double t = (double)k * ts;
        for (unsigned i = 0U; i <= n; i++) {
            /* i-th derivative of 0.5 sin(t) */
            tab_yd[k][i] = (float)(0.5 * sin(t + (double)i * 1.5707963267948966));
        }
        for (unsigned i = 0U; i < n; i++) {
            tab_x[k][i] = tab_yd[k][i] + (float)(0.02 * cos(3.0 * t + (double)i));
        }
    }
}

/* Run `steps` control periods; returns a checksum so the work is not optimised away. */
static double run(ctl_t *c, unsigned long steps)
{
    double sum = 0.0;
    for (unsigned long k = 0UL; k < steps; k++) {
        ctl_output_t out;
        const unsigned long row = k % TABLE;
        (void)ctl_step(c, (uint64_t)((k + 1UL) * 1000UL), tab_x[row], tab_yd[row], &out);
        sum += (double)out.u;
    }
    return sum;
}

int main(int argc, char **argv)
{
    unsigned long steps = 2000000UL;
    const char *path = NULL;
    char err[512];
    static app_config_t cfg;
    ctl_params_t p;
    static ctl_t c;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--steps") == 0) {
            if ((i + 1) >= argc) {
                fprintf(stderr, "ctl_bench: --steps needs a number (see ctl_bench --help)\n");
                return 2;
            }
            char *end = NULL;
            const char *text = argv[++i];
            errno = 0;
            steps = strtoul(text, &end, 10);
            if ((end == text) || (*end != '\0') || (errno == ERANGE) || (text[0] == '-') ||
                (steps == 0UL) || (steps > 1000000000UL)) {
                fprintf(stderr, "ctl_bench: --steps '%s': expected a whole number from 1 to "
                                "1000000000\n", text);
                return 2;
            }
        } else if ((strcmp(argv[i], "--help") == 0) || (strcmp(argv[i], "-h") == 0)) {
            usage(stdout);
            return 0;
        } else if ((strcmp(argv[i], "--version") == 0) || (strcmp(argv[i], "-V") == 0)) {
            printf("ctl_bench (rbfctl) %s\n", RBFCTL_VERSION);
            return 0;
        } else if ((argv[i][0] == '-') && (argv[i][1] != '\0')) {
            fprintf(stderr, "ctl_bench: unknown option '%s' (see ctl_bench --help)\n", argv[i]);
            return 2;
        } else if (path != NULL) {
            fprintf(stderr, "ctl_bench: one PARAMS.json, not '%s' too (see ctl_bench --help)\n",
                    argv[i]);
            return 2;
        } else {
            path = argv[i];
        }
    }
    if ((path == NULL) || (steps == 0UL)) {
        usage(stderr);
        return 2;
    }
    if (!params_load_file(path, &cfg, err, sizeof err) || (ctl_init(&c, &cfg.ctl) != CTL_OK)) {
        fprintf(stderr, "ctl_bench: %s\n", err);
        return 1;
    }
    p = cfg.ctl;
    p.adapt = true;
    make_inputs(p.order, (double)p.ts_s);
    (void)run(&c, steps / 10UL + 1UL); /* warm up */
    (void)ctl_init(&c, &p);
    const double t0 = now_s();
    const double sum = run(&c, steps);
    const double dt = now_s() - t0;
    printf("controller step (host, %s, order %u, f neurons %u, g neurons %u): %.1f ns/step "
           "over %lu steps (checksum %.3g)\n",
           path, (unsigned)p.order, (unsigned)p.f.n_neurons, (unsigned)p.g.n_neurons,
           dt * 1e9 / (double)steps, steps, sum);
    return 0;
}
