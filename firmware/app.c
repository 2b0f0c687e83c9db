/** @file app.c @brief Firmware application, see app.h. */
#include "app.h"

#include <string.h>

#include "app_xcp.h"

ctl_status_t app_init(app_t *a, const app_config_t *cfg)
{
    ctl_status_t st = CTL_OK;
    if ((a == NULL) || (cfg == NULL)) {
        st = CTL_ERR_NULL;
    } else {
        /* everything is checked before *a is touched: a rejected config leaves it */
        st = ctl_validate(&cfg->ctl);
        if ((st == CTL_OK) && ((cfg->stale_periods < 1U) || (cfg->telemetry_divider < 1U))) {
            st = CTL_ERR_APP_CONFIG;
        }
        if ((st == CTL_OK) && !reference_valid(&cfg->ref, cfg->ctl.order)) {
            st = CTL_ERR_REFERENCE;
        }
        if ((st == CTL_OK) && !app_xcp_config_valid(&cfg->xcp)) {
            st = CTL_ERR_APP_CONFIG;
        }
        if (st == CTL_OK) {
            memset(a, 0, sizeof *a);
            a->ref = cfg->ref;
            a->stale_periods = cfg->stale_periods;
            a->telemetry_divider = cfg->telemetry_divider;
            st = ctl_init(&a->ctl, &cfg->ctl);
            proto_rx_init(&a->rx, cfg->ctl.order);
            a->state = APP_WAITING;
            a->u = cfg->ctl.u_safe;
            a->status = PROTO_STATUS_SAFE;
            app_xcp_init(a, &cfg->xcp);
        }
    }
    return st;
}

static void queue(app_t *a, const proto_frame_t *f);

bool app_on_frame(app_t *a, uint32_t id, uint8_t len, const uint8_t data[])
{
    proto_sample_t s;
    if (a->xcp_on && (id == a->xcp.cfg.id_cmd)) {
        proto_frame_t res;
        if (xcp_command(&a->xcp, data, len, &res)) {
            queue(a, &res);
        }
        return false;
    }
    const bool complete = proto_rx_frame(&a->rx, id, len, data, &s);
    if (complete) {
        a->latest = s;
        a->fresh = true;
    }
    return complete;
}

/* Plant time of the sample, extended to 64 bits, with a new time base on a restart. */
static uint64_t sample_time(app_t *a, const proto_sample_t *s, uint64_t *t_plant)
{
    const bool restart = ((s->flags & PROTO_FLAG_RESTART) != 0U);
    const uint32_t back = a->last_plant_us - s->time_us;
    bool new_run = restart;
    if (a->have_time && !restart && (s->time_us < a->last_plant_us)) {
        if (back < 0x80000000U) {
            new_run = true; /* went backwards: the plant restarted without saying so */
        } else {
            a->plant_epoch_us += 0x100000000ULL; /* 32-bit wrap */
        }
    }
    if (new_run && a->have_time) {
        a->restarts++;
        /* the plant's start resent (a lockstep or real-time plant sends its first sample
         * again, under a new counter, until it is answered: under load that is many
         * periods) is one start, not a source event */
        if (!(restart && a->last_restart && (s->time_us == a->last_plant_us))) {
            a->source_restarts++;
        }
        a->plant_epoch_us = 0U;
        a->t_offset_us = a->t_ctl_us + 1U;
    }
    a->have_time = true;
    a->last_restart = restart;
    a->last_plant_us = s->time_us;
    *t_plant = a->plant_epoch_us + (uint64_t)s->time_us;
    return *t_plant + a->t_offset_us;
}

static uint8_t status_of(const ctl_output_t *o)
{
    uint8_t st = 0U;
    st |= ((o->flags & CTL_FLAG_MAG_LIMIT) != 0U) ? PROTO_STATUS_MAG_LIMIT : 0U;
    st |= ((o->flags & CTL_FLAG_SLEW_LIMIT) != 0U) ? PROTO_STATUS_SLEW_LIMIT : 0U;
    st |= ((o->flags & CTL_FLAG_SWITCHING) != 0U) ? PROTO_STATUS_SWITCHING : 0U;
    st |= ((o->flags & CTL_FLAG_SAFE) != 0U) ? PROTO_STATUS_SAFE : 0U;
    st |= ((o->flags & CTL_FLAG_FROZEN) != 0U) ? PROTO_STATUS_FROZEN : 0U;
    st |= ((o->flags & CTL_FLAG_JUMP) != 0U) ? PROTO_STATUS_JUMP : 0U;
    return st;
}

/* The status bits of a period without the law (ctl_safe_step, ctl_hold): a calibration
 * that narrowed the range moved the command (MAG_LIMIT), by more than a slew step (JUMP). */
static uint8_t limit_status(uint32_t flags)
{
    uint8_t st = ((flags & CTL_FLAG_MAG_LIMIT) != 0U) ? PROTO_STATUS_MAG_LIMIT : 0U;
    st |= ((flags & CTL_FLAG_JUMP) != 0U) ? PROTO_STATUS_JUMP : 0U;
    return st;
}

static void control_fresh_sample(app_t *a)
{
    const unsigned n = a->ctl.p.order;
    uint64_t t_plant = 0U;
    const uint64_t t_ctl = sample_time(a, &a->latest, &t_plant);
    reference_derivatives(&a->ref, t_plant, n, a->yd);
    if (a->rejoin) { /* the first sample after a stale fault: start from where the plant is */
        float e[CTL_MAX_ORDER];
        for (unsigned i = 0U; i < n; i++) {
            e[i] = a->latest.x[i] - a->yd[i];
        }
        reentry_start(&a->reentry, n, a->ctl.p.lambda, t_plant, e);
        a->ctl.sw_valid = false; /* the switching action's last period was before the gap */
        a->rejoin = false;
    }
    reentry_apply(&a->reentry, t_plant, n, a->yd);
    (void)ctl_step(&a->ctl, t_ctl, a->latest.x, a->yd, &a->out);
    a->t_ctl_us = t_ctl;
    a->u = a->out.u;
    a->status = status_of(&a->out);
    a->echo = a->latest.counter;
    a->controlled++;
}

static void queue(app_t *a, const proto_frame_t *f)
{
    if (a->n_tx < APP_MAX_TX) {
        a->tx[a->n_tx++] = *f;
    } else {
        a->hal.tx_dropped++;
    }
}

static void queue_telemetry(app_t *a)
{
    proto_frame_t f;
    const ctl_counters_t *c = &a->ctl.count;
    const unsigned nf = ctl_theta_f_size(&a->ctl);
    const unsigned ng = ctl_theta_g_size(&a->ctl);
    const unsigned k = a->theta_cursor % (nf + ng);
    proto_encode_tlm_metric(&f, a->out.s, a->out.s_delta);
    queue(a, &f);
    proto_encode_tlm_control(&f, a->out.u_c, a->out.u_sw);
    queue(a, &f);
    if (k < nf) {
        proto_encode_tlm_theta(&f, 0U, (uint8_t)k, a->ctl.theta_f[k]);
    } else {
        proto_encode_tlm_theta(&f, 1U, (uint8_t)(k - nf), a->ctl.theta_g[k - nf]);
    }
    queue(a, &f);
    a->theta_cursor = (uint8_t)((k + 1U) % (nf + ng));
    proto_encode_tlm_counters(&f, c->rejected_nonfinite + c->rejected_time + c->numeric_faults,
                              c->clamps_f + c->clamps_g, a->hal.deadline_misses, a->stale_faults);
    queue(a, &f);
    proto_encode_tlm_bus(&f, &a->rx.stats);
    queue(a, &f);
    proto_encode_tlm_health(&f, a->two_sources ? (uint8_t)APP_FAULT_TWO_SOURCES
                                               : (uint8_t)a->state, a->restarts, a->rx.stats.unknown_id,
                            a->hal.error_frames, a->hal.tx_dropped);
    queue(a, &f);
    proto_encode_tlm_time(&f, (uint8_t)a->tlm_count, a->tick_time_us);
    queue(a, &f);
}

/* The two-sources check, once per tick (see APP_SOURCES_WINDOW in app.h): more than
 * APP_SOURCES_MAX_EVENTS source events in this window enter the fault; a window without one
 * ends it, and the next fresh sample re-enters as after a stale fault. */
static void check_sources(app_t *a)
{
    const uint32_t now = a->rx.stats.bad_counter + a->source_restarts;
    const uint32_t events = now - a->source_events;
    if ((events > APP_SOURCES_MAX_EVENTS) && !a->two_sources) {
        a->two_sources = true;
        a->source_faults++;
    }
    if ((a->ticks % APP_SOURCES_WINDOW) == 0U) {
        if (a->two_sources && (events == 0U)) {
            a->two_sources = false;
            a->state = APP_RUNNING;
            a->missing = 0U;
            a->rejoin = true;
        } else if (a->two_sources) {
            /* the next sample's counter is taken whatever it is: the producer that stays
             * may be the one whose counters were behind */
            proto_rx_resync(&a->rx);
        }
        a->source_events = now;
    }
}

/* A tick in the two-sources fault: the safe output; a sample is answered (its counter
 * echoed) and its time followed (restarts count), but not controlled. */
static void two_sources_step(app_t *a)
{
    uint32_t flags = 0U;
    if (a->fresh) {
        uint64_t t_plant = 0U;
        a->fresh = false;
        a->t_ctl_us = sample_time(a, &a->latest, &t_plant);
        a->echo = a->latest.counter;
    }
    a->missing = 0U;
    a->u = ctl_safe_step(&a->ctl, &flags); /* hold, then to u_safe at the slew */
    a->status = (uint8_t)(PROTO_STATUS_SAFE | limit_status(flags));
}

static void tick(app_t *a, bool sync, uint32_t fw_time_us)
{
    proto_frame_t f;
    a->ticks++;
    app_xcp_apply(a); /* between two periods: a calibration takes effect all at once */
    check_sources(a);
    if (a->two_sources) {
        two_sources_step(a);
    } else if (a->fresh) {
        a->fresh = false;
        a->missing = 0U;
        if (a->state == APP_STALE) {
            a->recoveries++;
            a->rejoin = true;
        }
        a->state = APP_RUNNING;
        control_fresh_sample(a);
    } else if (a->state == APP_WAITING) {
        uint32_t flags = 0U;
        a->u = ctl_safe_step(&a->ctl, &flags); /* u_safe, and a calibrated one at the slew */
        a->status = (uint8_t)(PROTO_STATUS_SAFE | limit_status(flags));
    } else {
        uint32_t flags = 0U;
        a->missing++;
        if (a->missing >= (uint32_t)a->stale_periods) {
            if (a->state != APP_STALE) {
                a->state = APP_STALE;
                a->stale_faults++;
                proto_rx_resync(&a->rx);
            }
            a->u = ctl_safe_step(&a->ctl, &flags); /* hold, then to u_safe at the slew */
            a->status = (uint8_t)(PROTO_STATUS_SAFE | PROTO_STATUS_STALE | limit_status(flags));
        } else { /* held, within a range a calibration narrowed (a jump: this period only) */
            a->u = ctl_hold(&a->ctl, &flags);
            a->status = (uint8_t)((a->status & (uint8_t)~PROTO_STATUS_JUMP) | limit_status(flags));
        }
    }
    proto_encode_actuator(&f, a->tx_counter, a->u, a->status, a->echo);
    a->tx_counter++;
    queue(a, &f);
    if (sync) { /* right behind the command: the plant's period starts with both */
        proto_encode_sync(&f, a->sync_counter, fw_time_us);
        a->sync_counter++;
        queue(a, &f);
    }
    if ((a->ticks % a->telemetry_divider) == 0U) {
        if (!sync) {
            a->tick_time_us = (uint32_t)a->t_ctl_us; /* lockstep: the controller's clock */
        }
        queue_telemetry(a);
        a->tlm_count++;
    }
    if (a->xcp_on) { /* the period's event: DAQ packets after the control frames */
        const unsigned room = APP_MAX_TX - a->n_tx;
        const uint32_t now = sync ? fw_time_us : (uint32_t)a->t_ctl_us;
        a->n_tx += xcp_event(&a->xcp, now, &a->tx[a->n_tx], (room > 0U) ? room - 1U : 0U);
    }
}

void app_tick(app_t *a)
{
    tick(a, false, 0U);
}

void app_tick_sync(app_t *a, uint32_t fw_time_us)
{
    a->tick_time_us = fw_time_us;
    tick(a, true, fw_time_us);
}

unsigned app_take_tx(app_t *a, proto_frame_t out[], unsigned max)
{
    const unsigned n = (a->n_tx < max) ? a->n_tx : max;
    const unsigned rest = a->n_tx - n;
    memcpy(out, a->tx, n * sizeof out[0]);
    memmove(a->tx, &a->tx[n], rest * sizeof a->tx[0]);
    a->n_tx = rest;
    return n;
}
