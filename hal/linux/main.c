/**
 * @file main.c
 * @brief The firmware as a Linux process: build/host/firmware --can IF --params FILE
 *        [--lockstep] [--rate HZ] ...  (see usage()).
 *
 * Real time: a periodic loop on CLOCK_MONOTONIC (absolute deadlines); each period it reads
 * every waiting frame, runs app_tick() and sends the actuator and telemetry frames.
 * Lockstep: the tick is driven by the plant's samples: a complete sample runs app_tick() at
 * once; a lockstep time-out without one runs a tick that counts towards the stale fault.
 * SIGINT/SIGTERM stop the loop cleanly and print a summary (also as JSON with --summary).
 */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "app_bridge.h"
#include "hal_can.h"
#include "hal_timer.h"
#include "params_json.h"

static volatile sig_atomic_t stop_signal = 0;

static void on_signal(int sig)
{
    stop_signal = sig;
}

typedef struct {
    const char *can;
    const char *params;
    const char *summary;
    int lockstep;
    double rate_hz;
    double lockstep_timeout_ms;
    double duration_s;
    int quiet;
    int no_rt;
} options_t;

static void usage(FILE *to)
{
    fprintf(to,
            "usage: firmware --can IF --params PARAMS.json [--lockstep] [--rate HZ]\n"
            "                [--lockstep-timeout-ms MS] [--duration S] [--summary FILE]\n"
            "                [--no-rt] [--quiet]\n"
            "\n"
            "Runs the controller firmware on Linux, talking the rbfctl CAN protocol\n"
            "(firmware/protocol/rbfctl.dbc) on a SocketCAN interface.\n"
            "\n"
            "  --can IF        SocketCAN interface, e.g. vcan0 (create one: ip link add dev\n"
            "                  vcan0 type vcan && ip link set up vcan0)\n"
            "  --params FILE   controller configuration (PARAMS.json, see README)\n"
            "  --lockstep      tick on each complete plant sample instead of a timer\n"
            "  --rate HZ       control rate in real-time mode (default 1/ts_s of PARAMS)\n"
            "  --lockstep-timeout-ms MS  in lockstep, a period without a sample after which\n"
            "                  a tick counts towards the stale fault (default 50)\n"
            "  --duration S    stop after S seconds (default: run until SIGINT/SIGTERM)\n"
            "  --summary FILE  write the exit summary as JSON too\n"
            "  --no-rt         do not ask for SCHED_FIFO and mlockall\n"
            "  --quiet         no start-up lines\n"
            "\n"
            "Exit status: 0 after a clean stop, 1 bad parameters, 2 bad usage, 3 no CAN.\n");
}

static int parse_args(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof *o);
    o->lockstep_timeout_ms = 50.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const int has_val = (i + 1) < argc;
        if ((strcmp(a, "--help") == 0) || (strcmp(a, "-h") == 0)) {
            usage(stdout);
            exit(0);
        } else if ((strcmp(a, "--can") == 0) && has_val) {
            o->can = argv[++i];
        } else if ((strcmp(a, "--params") == 0) && has_val) {
            o->params = argv[++i];
        } else if ((strcmp(a, "--summary") == 0) && has_val) {
            o->summary = argv[++i];
        } else if ((strcmp(a, "--rate") == 0) && has_val) {
            o->rate_hz = strtod(argv[++i], NULL);
        } else if ((strcmp(a, "--lockstep-timeout-ms") == 0) && has_val) {
            o->lockstep_timeout_ms = strtod(argv[++i], NULL);
        } else if ((strcmp(a, "--duration") == 0) && has_val) {
            o->duration_s = strtod(argv[++i], NULL);
        } else if (strcmp(a, "--lockstep") == 0) {
            o->lockstep = 1;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--no-rt") == 0) {
            o->no_rt = 1;
        } else {
            fprintf(stderr, "firmware: unknown or incomplete option '%s'\n", a);
            return 0;
        }
    }
    if ((o->can == NULL) || (o->params == NULL)) {
        fprintf(stderr, "firmware: --can and --params are required\n");
        return 0;
    }
    if ((o->rate_hz < 0.0) || (o->rate_hz > 100000.0) || (o->lockstep_timeout_ms <= 0.0) ||
        (o->duration_s < 0.0)) {
        fprintf(stderr, "firmware: --rate must be in (0, 100000], --lockstep-timeout-ms > 0, "
                        "--duration >= 0\n");
        return 0;
    }
    return 1;
}

static void summary(const app_t *app, const options_t *o, double run_s, const char *why)
{
    hal_can_stats_t cs;
    hal_timer_stats_t ts;
    const proto_rx_stats_t *rx = &app->rx.stats;
    const ctl_counters_t *c = &app->ctl.count;
    hal_can_stats(&cs);
    hal_timer_stats(&ts);
    fprintf(stderr,
            "firmware: stopped (%s) after %.1f s: %u ticks, %u samples controlled, state %d\n"
            "  faults: stale %u (recovered %u), plant restarts %u\n"
            "  frames: rx %u tx %u; rejected: crc %u, counter %u, length %u, value %u, "
            "unknown id %u, incomplete samples %u; error frames %u, bus-off %u, tx dropped %u\n"
            "  controller: rejected inputs %u, clamps %u, switching steps %u, limited %u\n",
            why, run_s, (unsigned)app->ticks, (unsigned)app->controlled, (int)app->state,
            (unsigned)app->stale_faults, (unsigned)app->recoveries, (unsigned)app->restarts,
            (unsigned)cs.rx_frames, (unsigned)cs.tx_frames, (unsigned)rx->bad_crc,
            (unsigned)rx->bad_counter, (unsigned)rx->bad_length, (unsigned)rx->bad_value,
            (unsigned)rx->unknown_id, (unsigned)rx->incomplete, (unsigned)cs.error_frames,
            (unsigned)cs.bus_off, (unsigned)cs.tx_dropped,
            (unsigned)(c->rejected_nonfinite + c->rejected_time + c->numeric_faults),
            (unsigned)(c->clamps_f + c->clamps_g), (unsigned)c->switching_steps,
            (unsigned)(c->mag_limited_steps + c->slew_limited_steps));
    if (!o->lockstep) {
        fprintf(stderr,
                "  loop: %u periods, %u deadline misses, wake-up lateness p50 %u us, "
                "p99 %u us, max %u us\n",
                (unsigned)ts.periods, (unsigned)ts.overruns, (unsigned)ts.late_p50_us,
                (unsigned)ts.late_p99_us, (unsigned)ts.late_max_us);
    }
    if (o->summary != NULL) {
        FILE *f = fopen(o->summary, "w");
        if (f == NULL) {
            fprintf(stderr, "firmware: cannot write %s: %s\n", o->summary, strerror(errno));
            return;
        }
        fprintf(f,
                "{\"why\": \"%s\", \"run_s\": %.3f, \"lockstep\": %s, \"ticks\": %u, "
                "\"controlled\": %u, \"state\": %d, \"stale_faults\": %u, \"recoveries\": %u, "
                "\"restarts\": %u, \"rx_frames\": %u, \"tx_frames\": %u, \"bad_crc\": %u, "
                "\"bad_counter\": %u, \"bad_length\": %u, \"bad_value\": %u, \"unknown_id\": %u, "
                "\"incomplete\": %u, \"error_frames\": %u, \"tx_dropped\": %u, "
                "\"rejected_inputs\": %u, \"clamps\": %u, \"switching_steps\": %u, "
                "\"periods\": %u, \"deadline_misses\": %u, \"late_p50_us\": %u, "
                "\"late_p99_us\": %u, \"late_max_us\": %u}\n",
                why, run_s, o->lockstep ? "true" : "false", (unsigned)app->ticks,
                (unsigned)app->controlled, (int)app->state, (unsigned)app->stale_faults,
                (unsigned)app->recoveries, (unsigned)app->restarts, (unsigned)cs.rx_frames,
                (unsigned)cs.tx_frames, (unsigned)rx->bad_crc, (unsigned)rx->bad_counter,
                (unsigned)rx->bad_length, (unsigned)rx->bad_value, (unsigned)rx->unknown_id,
                (unsigned)rx->incomplete, (unsigned)cs.error_frames, (unsigned)cs.tx_dropped,
                (unsigned)(c->rejected_nonfinite + c->rejected_time + c->numeric_faults),
                (unsigned)(c->clamps_f + c->clamps_g), (unsigned)c->switching_steps,
                (unsigned)ts.periods, (unsigned)ts.overruns, (unsigned)ts.late_p50_us,
                (unsigned)ts.late_p99_us, (unsigned)ts.late_max_us);
        (void)fclose(f);
    }
}

/* What the real-time tick works on (hal_timer_on_tick). */
typedef struct {
    app_t *app;
    int read_failed;
} tick_ctx_t;

/* Real time: runs from hal_timer_wait() after each deadline. */
static void realtime_tick(void *p)
{
    tick_ctx_t *c = (tick_ctx_t *)p;
    if (app_bridge_drain(c->app, false) < 0) {
        c->read_failed = 1;
        return;
    }
    app_bridge_hal_stats(c->app);
    app_tick(c->app);
    app_bridge_send(c->app);
}

int main(int argc, char **argv)
{
    static app_config_t cfg;
    static app_t app;
    options_t o;
    char err[512];
    /* The plant's id block 0x100-0x17F: ids the protocol does not know are counted there. */
    const hal_can_filter_t filters[1] = {{PROTO_ID_PLANT_TIME, 0x780U}};

    if (!parse_args(argc, argv, &o)) {
        usage(stderr);
        return 2;
    }
    if (!params_load_file(o.params, &cfg, err, sizeof err)) {
        fprintf(stderr, "firmware: %s\n", err);
        return 1;
    }
    const ctl_status_t st = app_init(&app, &cfg);
    if (st != CTL_OK) {
        fprintf(stderr, "firmware: %s: %s\n", o.params, ctl_status_str(st));
        return 1;
    }
    if (hal_can_open(o.can, filters, 1U) != HAL_OK) {
        fprintf(stderr, "firmware: %s\n", hal_last_error());
        return 3;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);
    if (!o.no_rt && (hal_realtime_setup(50) != HAL_OK) && !o.quiet) {
        fprintf(stderr, "firmware: note: %s\n", hal_last_error());
    }
    const double rate = (o.rate_hz > 0.0) ? o.rate_hz : (1.0 / (double)cfg.ctl.ts_s);
    const uint32_t period_us = (uint32_t)(1e6 / rate + 0.5);
    if (!o.quiet) {
        fprintf(stderr, "firmware: %s, order %u, %s, %s %u us, stale after %u periods\n", o.can,
                (unsigned)cfg.ctl.order, o.lockstep ? "lockstep" : "real time",
                o.lockstep ? "lockstep time-out" : "period",
                o.lockstep ? (unsigned)(o.lockstep_timeout_ms * 1000.0) : (unsigned)period_us,
                (unsigned)cfg.stale_periods);
    }
    const uint64_t t0 = hal_time_us();
    const uint64_t end = (o.duration_s > 0.0) ? t0 + (uint64_t)(o.duration_s * 1e6) : 0U;
    const char *why = "signal";
    tick_ctx_t tick = {&app, 0};
    if (!o.lockstep) {
        hal_timer_on_tick(realtime_tick, &tick);
    }
    (void)hal_timer_start(period_us);
    while (stop_signal == 0) {
        if (o.lockstep) {
            if (hal_can_wait((uint32_t)(o.lockstep_timeout_ms * 1000.0)) == HAL_ERR_TIMEOUT) {
                app_bridge_hal_stats(&app);
                app_tick(&app);
                app_bridge_send(&app);
            }
            if (app_bridge_drain(&app, true) < 0) {
                why = "CAN read error";
                break;
            }
        } else {
            (void)hal_timer_wait(); /* runs realtime_tick() */
            if (tick.read_failed) {
                why = "CAN read error";
                break;
            }
        }
        if ((end != 0U) && (hal_time_us() >= end)) {
            why = "duration";
            break;
        }
    }
    if (stop_signal != 0) {
        why = (stop_signal == SIGINT) ? "SIGINT" : "SIGTERM";
    }
    summary(&app, &o, (double)(hal_time_us() - t0) * 1e-6, why);
    hal_can_close();
    return (strcmp(why, "CAN read error") == 0) ? 3 : 0;
}
