/** @file app_xcp.c @brief The application's side of XCP, see app_xcp.h. */
#include "app_xcp.h"

#include <stddef.h>
#include <string.h>

#define MEMBER_SIZE(m) ((uint32_t)sizeof(((const app_t *)NULL)->m))
#define OBJ(m, acc) {(uint32_t)offsetof(app_t, m), MEMBER_SIZE(m), (acc)}
#define RD XCP_ACCESS_READ
#define CAL XCP_ACCESS_CAL

/* What XCP may touch; any other byte of app_t is refused. Exported (app_xcp.h) so the A2L's
 * objects can be checked against it byte for byte (tests/py/test_xcp_offline.py). */
const xcp_object_t app_xcp_objects[] = {
    OBJ(out.u, RD),        OBJ(out.u_law, RD),    OBJ(out.u_c, RD),     OBJ(out.u_sw, RD),
    OBJ(out.s, RD),        OBJ(out.s_delta, RD),  OBJ(out.f_hat, RD),   OBJ(out.den, RD),
    OBJ(out.flags, RD),    OBJ(u, RD),            OBJ(status, RD),      OBJ(state, RD),
    OBJ(latest.x, RD),     OBJ(yd, RD),           OBJ(t_ctl_us, RD),    OBJ(ticks, RD),
    OBJ(controlled, RD),   OBJ(stale_faults, RD), OBJ(recoveries, RD),  OBJ(restarts, RD),
    OBJ(ctl.theta_f, RD),  OBJ(ctl.theta_g, RD),  OBJ(ctl.count, RD),   OBJ(rx.stats, RD),
    OBJ(hal, RD),          OBJ(xcp.stats, RD),    OBJ(cal_applied, RD), OBJ(cal_page, RD),
    OBJ(xcp.load_pct, RD), OBJ(xcp.cfg.base_bits_per_s, RD), OBJ(xcp.cfg.bitrate, RD),
    OBJ(xcp.cfg.max_load_pct, RD), OBJ(epk, RD), OBJ(cal, CAL),
};
const uint16_t app_xcp_n_objects = (uint16_t)(sizeof app_xcp_objects / sizeof app_xcp_objects[0]);

bool app_xcp_config_valid(const app_xcp_config_t *cfg)
{
    static const uint32_t taken[] = {PROTO_ID_SYNC, PROTO_ID_PLANT_TIME, PROTO_ID_ACTUATOR};
    bool good = !cfg->enabled;
    if (!good) {
        good = (cfg->id_cmd <= 0x7FFU) && (cfg->id_res <= 0x7FFU) &&
               (cfg->id_cmd != cfg->id_res) && (cfg->bitrate > 0U) &&
               (cfg->max_load_pct >= 1U) && (cfg->max_load_pct <= 100U) &&
               (cfg->clock_us != NULL) && (cfg->random != NULL);
        for (unsigned i = 0U; i < 2U; i++) {
            const uint32_t id = (i == 0U) ? cfg->id_cmd : cfg->id_res;
            for (unsigned k = 0U; k < sizeof taken / sizeof taken[0]; k++) {
                good = good && (id != taken[k]);
            }
            good = good && !((id > PROTO_ID_PLANT_TIME) &&
                             (id <= PROTO_ID_PLANT_TIME + CTL_MAX_ORDER)) &&
                   !((id >= PROTO_ID_TLM_FIRST) && (id <= PROTO_ID_TLM_LAST));
        }
    }
    return good;
}

/* DOWNLOAD into the working page: the whole tuning with the new bytes must be accepted. */
static uint8_t cal_write(void *user, uint32_t addr, const uint8_t data[], uint8_t len,
                         bool ecu_working)
{
    app_t *a = (app_t *)user;
    const uint32_t off = addr - (uint32_t)offsetof(app_t, cal);
    ctl_tuning_t cand = a->cal;
    uint8_t err = XCP_OK;
    memcpy((uint8_t *)&cand + off, data, len);
    if (ecu_working && (ctl_tuning_check(&a->ctl, &cand, NULL) != CTL_OK)) {
        err = XCP_ERR_OUT_OF_RANGE; /* the running controller keeps its parameters */
    } else {
        a->cal = cand;
        a->cal_pending = a->cal_pending || ecu_working;
    }
    return err;
}

/* SET_CAL_PAGE of the ECU: to the working page only if it is accepted whole. */
static uint8_t cal_page(void *user, uint8_t page)
{
    app_t *a = (app_t *)user;
    uint8_t err = XCP_OK;
    if ((page == 1U) && (ctl_tuning_check(&a->ctl, &a->cal, NULL) != CTL_OK)) {
        err = XCP_ERR_OUT_OF_RANGE;
    } else {
        a->cal_page = page;
        a->cal_pending = true;
    }
    return err;
}

/* The slave's clock: the HAL's (app_xcp_config_t.clock_us). */
static uint64_t xcp_clock(void *user)
{
    const app_t *a = (const app_t *)user;
    return a->xcp_clock();
}

/* The XCP address of a: its address where the whole app_t fits below 2^32 (the MCU image, the
 * non-PIE Linux firmware: the ELF's link address, which the A2L holds), else 0 (offsets into
 * app_t). */
static uint32_t xcp_base(const app_t *a)
{
    const uintptr_t p = (uintptr_t)a;
    return (p <= (uintptr_t)(UINT32_MAX - sizeof *a)) ? (uint32_t)p : 0U;
}

void app_xcp_init(app_t *a, const app_xcp_config_t *cfg)
{
    xcp_config_t x;
    const float rate = 1.0f / a->ctl.p.ts_s;
    const float frames = rate * (float)(a->ctl.p.order + 3U) + /* samples, actuator, sync */
                         7.0f * rate / (float)a->telemetry_divider;
    memset(&x, 0, sizeof x);
    ctl_tuning_get(&a->ctl.p, &a->cal);
    a->cal_ref = a->cal;
    a->cal_page = 1U;
    x.id_cmd = cfg->id_cmd;
    x.id_res = cfg->id_res;
    memcpy(x.secret, cfg->secret, sizeof x.secret);
    x.secret_set = cfg->secret_set;
    x.protect = XCP_RES_CALPAG | XCP_RES_DAQ;
    x.lockout_ms = cfg->lockout_ms;
    x.clock_us = xcp_clock;
    a->xcp_clock = cfg->clock_us;
    if (cfg->random != NULL) { /* NULL only with XCP off (app_xcp_config_valid) */
        cfg->random(x.entropy, (unsigned)sizeof x.entropy);
    }
    memset(a->epk, 0, sizeof a->epk);
    for (unsigned i = 0U; (cfg->epk != NULL) && (i + 1U < APP_EPK_LEN) && (cfg->epk[i] != '\0');
         i++) {
        a->epk[i] = cfg->epk[i];
    }
    x.event_period_us = (uint32_t)(a->ctl.p.ts_s * 1.0e6f + 0.5f);
    x.event_period_us = (x.event_period_us == 0U) ? 1U : x.event_period_us;
    x.bitrate = (cfg->bitrate == 0U) ? 1U : cfg->bitrate;
    x.base_bits_per_s = (uint32_t)(frames * (float)XCP_FRAME_BITS(8U) + 0.999f); /* all 8 B */
    x.max_load_pct = (cfg->max_load_pct == 0U) ? 1U : cfg->max_load_pct;
    x.objects = app_xcp_objects;
    x.n_objects = app_xcp_n_objects;
    x.memory = (uint8_t *)a;
    x.base = xcp_base(a);
    x.memory_size = (uint32_t)sizeof *a;
    x.cal_addr = (uint32_t)offsetof(app_t, cal);
    x.cal_size = (uint32_t)sizeof a->cal;
    x.cal_reference = (const uint8_t *)&a->cal_ref;
    x.cal_write = cal_write;
    x.cal_page = cal_page;
    x.user = a;
    x.name = "rbfctl";
    /* with XCP on every field was made valid above; off, the clock may be NULL: either way
     * the slave answers only when it could be set up */
    a->xcp_on = cfg->enabled && xcp_init(&a->xcp, &x);
    /* no copy of the secret and the random bytes left on the stack (volatile: not elided) */
    volatile uint8_t *wipe = (volatile uint8_t *)&x;
    for (size_t i = 0U; i < sizeof x; i++) {
        wipe[i] = 0U;
    }
}

void app_xcp_apply(app_t *a)
{
    if (a->cal_pending) {
        a->cal_pending = false;
        /* checked when written; checked again: only an accepted set reaches ctl_step */
        if (ctl_retune(&a->ctl, (a->cal_page == 1U) ? &a->cal : &a->cal_ref) == CTL_OK) {
            a->cal_applied++;
        }
    }
}
