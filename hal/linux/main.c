/**
 * @file main.c
 * @brief The firmware as a Linux process: build/host/firmware --can IF --params FILE
 *        [--lockstep] [--rate HZ] ...  (see usage()).
 *
 * Real time: a periodic loop on CLOCK_MONOTONIC (absolute deadlines); each period it reads
 * the waiting frames (at most APP_BRIDGE_FRAMES_PER_TICK), waits up to 30 % of a period for
 * a sample that is late, runs app_tick_sync() and sends the actuator, FW_SYNC, telemetry and
 * XCP frames.
 * Lockstep: the tick is driven by the plant's samples: a complete sample runs app_tick() at
 * once; a lockstep time-out without one runs a tick that counts towards the stale fault.
 * SIGINT/SIGTERM stop the loop cleanly and print a summary (also as JSON with --summary).
 */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "app_bridge.h"
#include "app_xcp.h"
#include "hal_can.h"
#include "hal_linux.h"
#include "hal_random.h"
#include "hal_timer.h"
#include "options.h"
#include "params_json.h"
#include "build_id.h"
#include "version.h"

static volatile sig_atomic_t stop_signal = 0;

static void on_signal(int sig)
{
    stop_signal = sig;
}


static uint32_t late_samples_waited; /* real time: ticks that waited for a late sample */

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
            "  faults: stale %u (recovered %u), two sources %u, plant restarts %u\n"
            "  frames: rx %u tx %u; rejected: crc %u, counter %u, length %u, value %u, "
            "unknown id %u, incomplete samples %u; lost in the receive queue %u; error frames "
            "%u, bus-off %u, tx dropped %u\n"
            "  controller: rejected inputs %u, clamps %u, switching steps %u, limited %u\n",
            why, run_s, (unsigned)app->ticks, (unsigned)app->controlled, (int)app->state,
            (unsigned)app->stale_faults, (unsigned)app->recoveries,
            (unsigned)app->source_faults, (unsigned)app->restarts, (unsigned)cs.rx_frames, (unsigned)cs.tx_frames, (unsigned)rx->bad_crc,
            (unsigned)rx->bad_counter, (unsigned)rx->bad_length, (unsigned)rx->bad_value,
            (unsigned)rx->unknown_id, (unsigned)rx->incomplete, (unsigned)cs.rx_overruns,
            (unsigned)cs.error_frames, (unsigned)cs.bus_off, (unsigned)cs.tx_dropped,
            (unsigned)(c->rejected_nonfinite + c->rejected_time + c->numeric_faults),
            (unsigned)(c->clamps_f + c->clamps_g), (unsigned)c->switching_steps,
            (unsigned)(c->mag_limited_steps + c->slew_limited_steps));
    if (app->xcp_on) {
        const xcp_stats_t *x = &app->xcp.stats;
        fprintf(stderr,
                "  xcp: %u commands, %u errors, %u wrong keys, %u accesses refused, "
                "%u calibrations applied (%u refused), %u DAQ packets, %u not queued\n",
                (unsigned)x->commands, (unsigned)x->errors, (unsigned)x->bad_keys,
                (unsigned)x->denied, (unsigned)app->cal_applied, (unsigned)x->cal_refused,
                (unsigned)x->daq_packets, (unsigned)x->daq_overload);
    }
    if (!o->lockstep) {
        fprintf(stderr,
                "  loop: %u ticks on time, %u periods skipped (their deadline had passed "
                "when the loop waited), wake-up lateness p50 %u us, p99 %u us, max %u us; "
                "%u late samples waited for and controlled; %u ticks woke early and "
                "busy-waited (--spin-us)\n",
                (unsigned)ts.periods, (unsigned)ts.overruns, (unsigned)ts.late_p50_us,
                (unsigned)ts.late_p99_us, (unsigned)ts.late_max_us,
                (unsigned)late_samples_waited, (unsigned)ts.spun);
    }
    if (o->summary != NULL) {
        /* written under a temporary name, then renamed: a reader never sees half a file */
        char tmp[4096];
        (void)snprintf(tmp, sizeof tmp, "%s.part", o->summary);
        FILE *f = fopen(tmp, "w");
        if (f == NULL) {
            fprintf(stderr, "firmware: cannot write %s: %s\n", tmp, strerror(errno));
            return;
        }
        fprintf(f,
                "{\"why\": \"%s\", \"run_s\": %.3f, \"lockstep\": %s, \"ticks\": %u, "
                "\"controlled\": %u, \"state\": %d, \"stale_faults\": %u, \"recoveries\": %u, "
                "\"source_faults\": %u, \"restarts\": %u, \"rx_frames\": %u, \"tx_frames\": %u, \"bad_crc\": %u, "
                "\"bad_counter\": %u, \"bad_length\": %u, \"bad_value\": %u, \"unknown_id\": %u, "
                "\"incomplete\": %u, \"rx_queue_lost\": %u, \"error_frames\": %u, "
                "\"tx_dropped\": %u, "
                "\"rejected_inputs\": %u, \"clamps\": %u, \"switching_steps\": %u, "
                "\"periods\": %u, \"deadline_misses\": %u, \"late_p50_us\": %u, "
                "\"late_p99_us\": %u, \"late_max_us\": %u, \"late_samples_waited\": %u, "
                "\"spin_us\": %.0f, \"spun\": %u, \"cpu\": %.0f, "
                "\"xcp_commands\": %u, \"xcp_bad_keys\": %u, \"xcp_denied\": %u, "
                "\"cal_applied\": %u, \"xcp_daq_packets\": %u, \"xcp_daq_overload\": %u}\n",
                why, run_s, o->lockstep ? "true" : "false", (unsigned)app->ticks,
                (unsigned)app->controlled, (int)app->state, (unsigned)app->stale_faults,
                (unsigned)app->recoveries, (unsigned)app->source_faults,
                (unsigned)app->restarts, (unsigned)cs.rx_frames, (unsigned)cs.tx_frames, (unsigned)rx->bad_crc, (unsigned)rx->bad_counter,
                (unsigned)rx->bad_length, (unsigned)rx->bad_value, (unsigned)rx->unknown_id,
                (unsigned)rx->incomplete, (unsigned)cs.rx_overruns, (unsigned)cs.error_frames,
                (unsigned)cs.tx_dropped,
                (unsigned)(c->rejected_nonfinite + c->rejected_time + c->numeric_faults),
                (unsigned)(c->clamps_f + c->clamps_g), (unsigned)c->switching_steps,
                (unsigned)ts.periods, (unsigned)ts.overruns, (unsigned)ts.late_p50_us,
                (unsigned)ts.late_p99_us, (unsigned)ts.late_max_us,
                (unsigned)late_samples_waited, o->spin_us, (unsigned)ts.spun, o->cpu,
                (unsigned)app->xcp.stats.commands,
                (unsigned)app->xcp.stats.bad_keys, (unsigned)app->xcp.stats.denied,
                (unsigned)app->cal_applied, (unsigned)app->xcp.stats.daq_packets,
                (unsigned)app->xcp.stats.daq_overload);
        const int bad = ferror(f) | fclose(f);
        if ((bad != 0) || (rename(tmp, o->summary) != 0)) {
            fprintf(stderr, "firmware: cannot write %s: %s\n", o->summary, strerror(errno));
            (void)remove(tmp);
        }
    }
}

/* Microseconds before each deadline that the real-time loop stops answering XCP and sleeps on
 * the timer alone (answer_until_deadline). */
#define REALTIME_GUARD_US 150U

/* What the real-time tick works on (hal_timer_on_tick). */
typedef struct {
    app_t *app;
    int read_failed;
    uint32_t window_us;     /* wait this long past the deadline for a late sample */
    uint32_t waited;        /* ticks that waited for their sample and got it */
} tick_ctx_t;

/* Real time: runs from hal_timer_wait() after each deadline. */
static void realtime_tick(void *p)
{
    tick_ctx_t *c = (tick_ctx_t *)p;
    if (app_bridge_drain(c->app, false, APP_BRIDGE_FRAMES_PER_TICK) < 0) {
        c->read_failed = 1;
        return;
    }
    /* The sample answering the last FW_SYNC is late (the last tick was late, or the plant
     * was): wait for it a bounded time, sleeping, so a late tick does not cost a period. */
    if (!c->app->fresh && (c->app->state == APP_RUNNING) && (c->window_us > 0U)) {
        const uint64_t end = hal_time_us() + c->window_us;
        uint64_t now = hal_time_us();
        while (!c->app->fresh && (now < end)) {
            (void)hal_can_wait((uint32_t)(end - now));
            if (app_bridge_drain(c->app, false, APP_BRIDGE_FRAMES_PER_TICK) < 0) {
                c->read_failed = 1;
                return;
            }
            now = hal_time_us();
        }
        c->waited += c->app->fresh ? 1U : 0U;
    }
    app_bridge_hal_stats(c->app);
    app_tick_sync(c->app, (uint32_t)hal_time_us()); /* FW_SYNC: the plant's period clock */
    app_bridge_send(c->app);
}

/* Lockstep: a tick per complete sample; a tick without one when none came for the time-out
 * (counted towards the stale fault), even while other frames keep arriving. */
static const char *run_lockstep(app_t *app, const options_t *o, uint64_t end)
{
    const uint64_t timeout_us = (uint64_t)(o->lockstep_timeout_ms * 1000.0 + 0.5);
    uint64_t last_tick = hal_time_us();
    while (stop_signal == 0) {
        const uint64_t now = hal_time_us();
        if (now - last_tick >= timeout_us) {
            app_bridge_hal_stats(app);
            app_tick(app);
            app_bridge_send(app);
            last_tick = now;
        } else {
            (void)hal_can_wait((uint32_t)(timeout_us - (now - last_tick)));
        }
        const uint32_t ticks = app->ticks;
        if (app_bridge_drain(app, true, APP_BRIDGE_FRAMES_PER_TICK) < 0) {
            return "CAN read error";
        }
        if (app->ticks != ticks) {
            last_tick = hal_time_us();
        }
        if ((end != 0U) && (hal_time_us() >= end)) {
            return "duration";
        }
    }
    return "signal";
}

/* Real time, between two ticks, with XCP on: frames are taken as they come, so an XCP
 * command is answered at once (app_bridge_drain sends the response), not with the next
 * tick; a sample is kept for the tick as before. The last guard_us before the deadline are
 * left to the timer's sleep, whose wake-up is the precise one. Without XCP the loop sleeps
 * to the deadline and reads the frames at the tick (no wake-up per frame). */
static int answer_until_deadline(app_t *app, uint32_t guard_us)
{
    const uint64_t deadline = hal_linux_timer_deadline_us();
    uint64_t now = hal_time_us();
    while ((stop_signal == 0) && (now + guard_us < deadline)) {
        if ((hal_can_wait((uint32_t)(deadline - guard_us - now)) == HAL_OK) &&
            (app_bridge_drain(app, false, APP_BRIDGE_FRAMES_PER_TICK) < 0)) {
            return -1;
        }
        now = hal_time_us();
    }
    return 0;
}

static const char *run_realtime(app_t *app, uint64_t end, uint32_t period_us, uint32_t spin_us)
{
    tick_ctx_t tick = {app, 0, period_us / 10U * 3U, 0U}; /* wait up to 30% of a period */
    const uint32_t guard_us = spin_us + REALTIME_GUARD_US;
    hal_timer_on_tick(realtime_tick, &tick);
    while (stop_signal == 0) {
        if (app->xcp_on && (answer_until_deadline(app, guard_us) < 0)) {
            return "CAN read error";
        }
        (void)hal_timer_wait(); /* runs realtime_tick(); returns early on a signal */
        late_samples_waited = tick.waited;
        if (tick.read_failed) {
            return "CAN read error";
        }
        if ((end != 0U) && (hal_time_us() >= end)) {
            return "duration";
        }
    }
    return "signal";
}

/* The application, global so that the ELF's symbols give its address: the XCP addresses
 * are its bytes' own (app_xcp.h), as the A2L holds them, and a2ltool --update finds it. */
app_t rbfctl_app;

/* The image's build identity, the A2L's EPK (RBFCTL_BUILD_ID: a hash of the sources, made by
 * the Makefile). */
const char rbfctl_epk[] = "rbfctl " RBFCTL_VERSION " linux " RBFCTL_BUILD_ID;
/* all of it fits app_t.epk, which XCP reads: the A2L's EPK is the whole string */
CTL_STATIC_ASSERT(sizeof rbfctl_epk <= APP_EPK_LEN, epk_fits_app_t);

int main(int argc, char **argv)
{
    static app_config_t cfg;
    options_t o;
    char err[512];
    /* The plant's id block 0x100-0x17F: ids the protocol does not know are counted there;
     * frames outside the block never pass the kernel's filter and are not counted. */
    hal_can_filter_t filters[2] = {{PROTO_ID_PLANT_TIME, 0x780U}, {APP_XCP_ID_CMD, 0x7FFU}};

    if (!options_parse(argc, argv, &o)) {
        fprintf(stderr, "firmware: see firmware --help\n");
        return 2;
    }
    if (!params_load_file(o.params, &cfg, err, sizeof err)) {
        fprintf(stderr, "firmware: %s\n", err);
        return 1;
    }
    cfg.xcp.enabled = !o.no_xcp;
    cfg.xcp.id_cmd = (uint32_t)o.xcp_cmd_id;
    cfg.xcp.id_res = (uint32_t)o.xcp_res_id;
    cfg.xcp.bitrate = (o.bitrate > 0.0) ? (uint32_t)o.bitrate : 1000000U;
    cfg.xcp.max_load_pct = (uint8_t)o.xcp_max_load;
    cfg.xcp.lockout_ms = (uint16_t)ceil(o.xcp_lockout_ms); /* 0.5 ms: 1 ms, not none */
    cfg.xcp.clock_us = hal_time_us;
    cfg.xcp.random = hal_random;
    cfg.xcp.epk = rbfctl_epk;
    if (o.xcp_secret_file != NULL) {
        if (!options_read_secret(o.xcp_secret_file, cfg.xcp.secret)) {
            return 2;
        }
        cfg.xcp.secret_set = true;
    }
    if (!app_xcp_config_valid(&cfg.xcp)) {
        fprintf(stderr, "firmware: XCP identifiers 0x%03X and 0x%03X: they must differ and be "
                        "none of the protocol's (0x080, 0x100-0x104, 0x180, 0x200-0x206)\n",
                (unsigned)cfg.xcp.id_cmd, (unsigned)cfg.xcp.id_res);
        return 2;
    }
    filters[1].id = cfg.xcp.id_cmd;
    const ctl_status_t st = app_init(&rbfctl_app, &cfg);
    if (st != CTL_OK) {
        fprintf(stderr, "firmware: %s: %s\n", o.params, ctl_status_str(st));
        return 1;
    }
    if (o.check_only) {
        printf("%s: accepted: order %u, f %u + 1 and g %u + 1 estimates, ts_s %g s\n", o.params,
               (unsigned)cfg.ctl.order, (unsigned)cfg.ctl.f.n_neurons,
               (unsigned)cfg.ctl.g.n_neurons, (double)cfg.ctl.ts_s);
        return 0;
    }
    const double rate = (o.rate_hz > 0.0) ? o.rate_hz : (1.0 / (double)cfg.ctl.ts_s);
    const double period = floor(1e6 / rate + 0.5);
    const int timable = (period >= 1.0) && (period <= 4294967295.0);
    if (!o.lockstep && !timable) {
        fprintf(stderr, "firmware: a period of %g us cannot be timed (rate %g Hz): the loop "
                        "counts whole microseconds\n", 1e6 / rate, rate);
        return 2;
    }
    const uint32_t period_us = timable ? (uint32_t)period : 0U; /* unused in lockstep */
    if (!o.lockstep && (o.spin_us >= (double)(period_us / 2U)) && (o.spin_us > 0.0)) {
        fprintf(stderr, "firmware: --spin-us %g must be less than half the period (%u us)\n",
                o.spin_us, (unsigned)period_us);
        return 2;
    }
    if ((o.cpu >= 0.0) && (hal_linux_pin_cpu((unsigned)o.cpu) != HAL_OK)) {
        fprintf(stderr, "firmware: --cpu: %s\n", hal_last_error());
        return 2;
    }
    hal_linux_timer_spin(o.lockstep ? 0U : (uint32_t)o.spin_us);
    if (hal_can_open(o.channel, filters, cfg.xcp.enabled ? 2U : 1U) != HAL_OK) {
        fprintf(stderr, "firmware: %s\n", hal_last_error());
        return 3;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)sigaction(SIGHUP, &sa, NULL);
    if (!o.no_rt && (hal_realtime_setup(50) != HAL_OK) && !o.quiet) {
        fprintf(stderr, "firmware: note: %s\n", hal_last_error());
    }
    if (!o.quiet) {
        fprintf(stderr, "firmware %s: %s, order %u, %s, %s %u us, stale after %u periods\n",
                RBFCTL_VERSION, o.channel, (unsigned)cfg.ctl.order,
                o.lockstep ? "lockstep" : "real time",
                o.lockstep ? "lockstep time-out" : "period",
                o.lockstep ? (unsigned)(o.lockstep_timeout_ms * 1000.0 + 0.5) : (unsigned)period_us,
                (unsigned)cfg.stale_periods);
        if (cfg.xcp.enabled) {
            fprintf(stderr, "firmware: XCP on 0x%03X/0x%03X, EPK \"%s\", seeds from %s\n",
                    (unsigned)cfg.xcp.id_cmd, (unsigned)cfg.xcp.id_res, rbfctl_epk,
                    hal_random_source());
        }
        if (o.cpu >= 0.0) {
            fprintf(stderr, "firmware: on CPU %.0f only\n", o.cpu);
        }
        if (!o.lockstep && (o.spin_us > 0.0)) {
            fprintf(stderr, "firmware: busy-waits the last %.0f us before each tick\n",
                    o.spin_us);
        }
        if (o.bitrate > 0.0) {
            fprintf(stderr, "firmware: note: --bitrate %.0f is not applied: a SocketCAN "
                            "interface has the bitrate 'ip link' gave it\n", o.bitrate);
        }
    }
    const uint64_t t0 = hal_time_us();
    const uint64_t end = (o.duration_s > 0.0) ? t0 + (uint64_t)(o.duration_s * 1e6) : 0U;
    if (!o.lockstep && (hal_timer_start(period_us) != HAL_OK)) {
        fprintf(stderr, "firmware: %s\n", hal_last_error());
        hal_can_close();
        return 4;
    }
    const char *why = o.lockstep ? run_lockstep(&rbfctl_app, &o, end)
                                 : run_realtime(&rbfctl_app, end, period_us,
                                                (uint32_t)o.spin_us);
    if (stop_signal != 0) {
        why = (stop_signal == SIGINT) ? "SIGINT" : (stop_signal == SIGTERM) ? "SIGTERM" : "SIGHUP";
    }
    summary(&rbfctl_app, &o, (double)(hal_time_us() - t0) * 1e-6, why);
    hal_can_close();
    return (strcmp(why, "CAN read error") == 0) ? 3 : 0;
}
