/**
 * @file test_app_xcp.c
 * @brief Calibration through the application (firmware/app_xcp.c, firmware/control/
 *        tuning.c): a bad or partial set never reaches ctl_step, a good one takes effect all
 *        at once at the next tick, the estimates survive a retune, the pages, the access
 *        table's view of app_t, and the XCP configuration app_init refuses.
 */
#include "test_common.h"

#include <stddef.h>

#include "app.h"
#include "app_xcp.h"
#include "tuning.h"

static app_config_t cfg;
static app_t app;
static const uint8_t SECRET[16] = {0xA5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
static uint64_t fake_now_us;
static uint8_t fake_random_byte;

static uint64_t fake_clock(void)
{
    return fake_now_us;
}

static void fake_random(uint8_t out[], unsigned n)
{
    for (unsigned i = 0U; i < n; i++) {
        out[i] = fake_random_byte++;
    }
}

/* The XCP address of a byte of app: its offset from the slave's base (app_xcp.h). */
static uint32_t xaddr(size_t offset)
{
    return app.xcp.cfg.base + (uint32_t)offset;
}

#define ADDR4(a) (uint8_t)(a), (uint8_t)((a) >> 8), (uint8_t)((a) >> 16), (uint8_t)((a) >> 24)

static int setup(void **state)
{
    (void)state;
    memset(&cfg, 0, sizeof cfg);
    test_params_paper(&cfg.ctl);
    cfg.stale_periods = 3U;
    cfg.telemetry_divider = 4U;
    cfg.xcp.enabled = true;
    cfg.xcp.id_cmd = APP_XCP_ID_CMD;
    cfg.xcp.id_res = APP_XCP_ID_RES;
    cfg.xcp.secret_set = true;
    memcpy(cfg.xcp.secret, SECRET, sizeof SECRET);
    cfg.xcp.bitrate = 1000000U;
    cfg.xcp.max_load_pct = 100U;
    cfg.xcp.lockout_ms = 10U;
    cfg.xcp.clock_us = fake_clock;
    cfg.xcp.random = fake_random;
    cfg.xcp.epk = "rbfctl test epk";
    return (app_init(&app, &cfg) == CTL_OK) ? 0 : -1;
}

/* One XCP command through app_on_frame; the response (id_res) in *r, or r->len 0. */
static void xcp(proto_frame_t *r, unsigned n, const uint8_t *d)
{
    proto_frame_t out[APP_MAX_TX];
    memset(r, 0, sizeof *r);
    assert_false(app_on_frame(&app, APP_XCP_ID_CMD, (uint8_t)n, d));
    const unsigned k = app_take_tx(&app, out, APP_MAX_TX);
    if (k > 0U) {
        assert_int_equal(k, 1U);
        assert_int_equal(out[0].id, APP_XCP_ID_RES);
        *r = out[0];
    }
}

#define XCP(r, ...) xcp((r), sizeof((const uint8_t[]){__VA_ARGS__}), (const uint8_t[]){__VA_ARGS__})

static void connect_unlock(void)
{
    proto_frame_t r;
    uint8_t key[XCP_KEY_LEN];
    XCP(&r, 0xFF, 0x00);
    assert_int_equal(r.data[0], 0xFF);
    XCP(&r, 0xF8, 0x00, XCP_RES_CALPAG);
    xcp_key(SECRET, &r.data[2], XCP_RES_CALPAG, key);
    XCP(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]);
    assert_int_equal(r.data[0], 0xFF);
}

/* DOWNLOAD a float at the offset of a member of app.cal. */
static void download(proto_frame_t *r, size_t member_offset, float v)
{
    uint8_t b[4];
    const uint32_t addr = xaddr(offsetof(app_t, cal) + member_offset);
    memcpy(b, &v, 4);
    XCP(r, 0xF6, 0, 0, 0, ADDR4(addr));
    assert_int_equal(r->data[0], 0xFF);
    XCP(r, 0xF0, 4, b[0], b[1], b[2], b[3]);
}

static void tick(void)
{
    proto_frame_t out[APP_MAX_TX];
    app_tick(&app);
    (void)app_take_tx(&app, out, APP_MAX_TX);
}

static void feed_and_tick(uint8_t counter, uint32_t t_us)
{
    proto_frame_t f[3];
    proto_frame_t out[APP_MAX_TX];
    proto_encode_plant_time(&f[0], counter, t_us, 2U, 0U);
    proto_encode_plant_x(&f[1], 0U, counter, 0.05f);
    proto_encode_plant_x(&f[2], 1U, counter, -0.2f);
    for (unsigned i = 0U; i < 3U; i++) {
        (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
    }
    app_tick(&app);
    (void)app_take_tx(&app, out, APP_MAX_TX);
}

static void a_good_value_takes_effect_at_the_next_tick_with_the_estimates_kept(void **state)
{
    (void)state;
    proto_frame_t r;
    for (uint8_t k = 0U; k < 50U; k++) {
        feed_and_tick(k, 1000U * k);
    }
    float theta[CTL_MAX_THETA];
    memcpy(theta, app.ctl.theta_f, sizeof theta);
    connect_unlock();
    download(&r, offsetof(ctl_tuning_t, k_s), 35.0f);
    assert_int_equal(r.len, 1U);
    assert_near(app.cal.k_s, 35.0f, 0.0f);   /* on the working page */
    assert_near(app.ctl.p.k_s, 20.0f, 0.0f); /* not yet in the controller */
    assert_int_equal(app.cal_applied, 0U);
    download(&r, offsetof(ctl_tuning_t, lambda), 5.0f);
    assert_near(app.ctl.p.lambda, 10.0f, 0.0f);
    tick(); /* between two periods: both at once */
    assert_near(app.ctl.p.k_s, 35.0f, 0.0f);
    assert_near(app.ctl.p.lambda, 5.0f, 0.0f);
    assert_near(app.ctl.metric.coeff[1], 5.0f, 0.0f); /* S's coefficient follows lambda */
    assert_memory_equal(theta, app.ctl.theta_f, sizeof theta);
    assert_int_equal(app.cal_applied, 1U);
}

static void a_bad_value_is_refused_and_never_reaches_the_controller(void **state)
{
    (void)state;
    proto_frame_t r;
    connect_unlock();
    download(&r, offsetof(ctl_tuning_t, phi), 0.5f); /* phi > s_lim = 0.1: invalid */
    assert_int_equal(r.len, 2U);
    assert_int_equal(r.data[0], 0xFE);
    assert_int_equal(r.data[1], XCP_ERR_OUT_OF_RANGE);
    download(&r, offsetof(ctl_tuning_t, u_max), NAN);
    assert_int_equal(r.data[1], XCP_ERR_OUT_OF_RANGE);
    assert_near(app.cal.phi, cfg.ctl.phi, 0.0f);
    tick();
    assert_near(app.ctl.p.phi, cfg.ctl.phi, 0.0f);
    assert_near(app.ctl.p.u_max, cfg.ctl.u_max, 0.0f);
    assert_int_equal(app.cal_applied, 0U);
    assert_int_equal(app.xcp.stats.cal_refused, 2U);
}

static void on_the_reference_page_edits_are_checked_whole_when_switching_back(void **state)
{
    (void)state;
    proto_frame_t r;
    connect_unlock();
    XCP(&r, 0xEB, 0x01, 0, 0); /* the ECU runs on the reference page */
    assert_int_equal(r.data[0], 0xFF);
    /* s_lim first, then phi: each alone would be invalid against the other's old value */
    download(&r, offsetof(ctl_tuning_t, phi), 0.2f);
    assert_int_equal(r.data[0], 0xFF); /* unchecked while the ECU is on the reference */
    XCP(&r, 0xEB, 0x01, 0, 1);         /* phi 0.2 > s_lim 0.1: the page is refused */
    assert_int_equal(r.data[1], XCP_ERR_OUT_OF_RANGE);
    XCP(&r, 0xEA, 0x01, 0);
    assert_int_equal(r.data[3], 0U);
    download(&r, offsetof(ctl_tuning_t, s_lim), 0.5f);
    XCP(&r, 0xEB, 0x01, 0, 1);
    assert_int_equal(r.data[0], 0xFF);
    tick();
    assert_near(app.ctl.p.phi, 0.2f, 0.0f);
    assert_near(app.ctl.p.s_lim, 0.5f, 0.0f);
    XCP(&r, 0xEB, 0x01, 0, 0); /* and back to the configuration */
    tick();
    assert_near(app.ctl.p.phi, cfg.ctl.phi, 0.0f);
    assert_int_equal(app.cal_page, 0U);
}

static void xcp_reads_only_the_table(void **state)
{
    (void)state;
    proto_frame_t r;
    const uint32_t s_addr = xaddr(offsetof(app_t, out.s));
    const uint32_t secret = xaddr(offsetof(app_t, xcp.cfg.secret));
    app.out.s = 1.25f;
    XCP(&r, 0xFF, 0x00);
    XCP(&r, 0xF4, 4, 0, 0, ADDR4(s_addr));
    assert_int_equal(r.len, 5U);
    assert_memory_equal(&r.data[1], &app.out.s, 4);
    XCP(&r, 0xF4, 4, 0, 0, ADDR4(secret)); /* the secret */
    assert_int_equal(r.data[0], 0xFE);
    assert_int_equal(r.data[1], XCP_ERR_ACCESS_DENIED);
}

static void daq_packets_follow_the_control_frames(void **state)
{
    (void)state;
    proto_frame_t r;
    proto_frame_t out[APP_MAX_TX];
    uint8_t key[XCP_KEY_LEN];
    const uint32_t s_addr = xaddr(offsetof(app_t, out.s));
    connect_unlock();
    XCP(&r, 0xF8, 0x00, XCP_RES_DAQ);
    xcp_key(SECRET, &r.data[2], XCP_RES_DAQ, key);
    XCP(&r, 0xF7, 6, key[0], key[1], key[2], key[3], key[4], key[5]);
    XCP(&r, 0xD6);
    XCP(&r, 0xD5, 0, 1, 0);
    XCP(&r, 0xD4, 0, 0, 0, 1);
    XCP(&r, 0xD3, 0, 0, 0, 0, 1);
    XCP(&r, 0xE2, 0, 0, 0, 0, 0);
    XCP(&r, 0xE1, 0xFF, 4, 0, ADDR4(s_addr));
    /* the control traffic (5 frames a period, telemetry every 4) takes 91 % of 1 Mbit/s: a
     * packet every period does not fit, one every other period does */
    XCP(&r, 0xE0, 0x00, 0, 0, 0, 0, 1, 0);
    XCP(&r, 0xDE, 0x01, 0, 0);
    assert_int_equal(r.data[1], XCP_ERR_DAQ_CONFIG);
    XCP(&r, 0xE0, 0x00, 0, 0, 0, 0, 2, 0);
    XCP(&r, 0xDE, 0x01, 0, 0);
    assert_int_equal(r.data[0], 0xFF);
    proto_frame_t f[3];
    proto_encode_plant_time(&f[0], 1U, 0U, 2U, 0U);
    proto_encode_plant_x(&f[1], 0U, 1U, 0.05f);
    proto_encode_plant_x(&f[2], 1U, 1U, -0.2f);
    for (unsigned i = 0U; i < 3U; i++) {
        (void)app_on_frame(&app, f[i].id, f[i].len, f[i].data);
    }
    app_tick(&app);
    const unsigned n = app_take_tx(&app, out, APP_MAX_TX);
    assert_int_equal(out[0].id, PROTO_ID_ACTUATOR);
    assert_int_equal(out[n - 1U].id, APP_XCP_ID_RES); /* last: the DAQ packet */
    assert_int_equal(out[n - 1U].data[0], 0U);
    assert_memory_equal(&out[n - 1U].data[1], &app.out.s, 4); /* this period's S */
}

static void app_init_refuses_xcp_ids_that_collide(void **state)
{
    (void)state;
    app_t other;
    app_config_t c = cfg;
    c.xcp.id_res = PROTO_ID_ACTUATOR;
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.id_res = 0x201U; /* a telemetry frame */
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.id_res = APP_XCP_ID_CMD;
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.id_res = 0x800U;
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.id_res = APP_XCP_ID_RES;
    c.xcp.max_load_pct = 0U;
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.max_load_pct = 100U;
    c.xcp.clock_us = NULL; /* lock-out and seeds need the HAL's clock */
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.clock_us = fake_clock;
    c.xcp.random = NULL; /* and its random source */
    assert_int_equal(app_init(&other, &c), CTL_ERR_APP_CONFIG);
    c.xcp.enabled = false; /* off: the rest is not looked at */
    assert_int_equal(app_init(&other, &c), CTL_OK);
}

/* The first seed a fresh start hands out for CAL/PAG, with the random source's bytes from
 * first_byte on; the clock stands still. */
static void first_seed(uint8_t first_byte, uint8_t seed[XCP_SEED_LEN])
{
    proto_frame_t r;
    fake_now_us = 1000U;
    fake_random_byte = first_byte;
    assert_int_equal(app_init(&app, &cfg), CTL_OK);
    XCP(&r, 0xFF, 0x00);
    XCP(&r, 0xF8, 0x00, XCP_RES_CALPAG);
    assert_int_equal(r.data[0], 0xFF);
    assert_int_equal(r.data[1], XCP_SEED_LEN);
    memcpy(seed, &r.data[2], XCP_SEED_LEN);
}

static void seeds_come_from_the_random_source_not_from_the_start(void **state)
{
    (void)state;
    uint8_t a[XCP_SEED_LEN];
    uint8_t b[XCP_SEED_LEN];
    uint8_t c[XCP_SEED_LEN];
    first_seed(0U, a);
    first_seed(0U, b); /* the same start with the same random bytes: the same seed */
    assert_memory_equal(a, b, XCP_SEED_LEN);
    first_seed(16U, c); /* a restart, other random bytes: another seed at the same time */
    assert_memory_not_equal(a, c, XCP_SEED_LEN);
}

static void the_epk_is_readable_where_the_a2l_says(void **state)
{
    (void)state;
    proto_frame_t r;
    char got[APP_EPK_LEN] = {0};
    const uint32_t at = xaddr(offsetof(app_t, epk));
    const uintptr_t self = (uintptr_t)&app;
    /* the base is the app_t's own address where that fits 32 bits (app_xcp.h) */
    assert_true((app.xcp.cfg.base == (uint32_t)self) ||
                ((app.xcp.cfg.base == 0U) && ((uintptr_t)(uint32_t)self != self)));
    XCP(&r, 0xFF, 0x00);
    for (unsigned i = 0U; i < APP_EPK_LEN; i += 4U) {
        const uint32_t a = at + i;
        XCP(&r, 0xF4, 4, 0, 0, ADDR4(a));
        assert_int_equal(r.data[0], 0xFF);
        memcpy(&got[i], &r.data[1], 4);
    }
    assert_string_equal(got, "rbfctl test epk");
}

static void retune_checks_the_structure_it_keeps(void **state)
{
    (void)state;
    ctl_tuning_t t;
    ctl_where_t w;
    ctl_tuning_get(&app.ctl.p, &t);
    t.gamma_f[3] = -1.0f;
    assert_int_equal(ctl_tuning_check(&app.ctl, &t, &w), CTL_ERR_GAMMA);
    assert_int_equal(w.net, 'f');
    assert_int_equal(w.index, 3);
    assert_near(app.ctl.p.f.gamma[3], cfg.ctl.f.gamma[3], 0.0f); /* unchanged after a check */
    assert_int_equal(ctl_retune(&app.ctl, &t), CTL_ERR_GAMMA);
    t.gamma_f[3] = 2.0f * cfg.ctl.f.gamma[3];
    assert_int_equal(ctl_retune(&app.ctl, &t), CTL_OK);
    assert_near(app.ctl.p.f.gamma[3], 2.0f * cfg.ctl.f.gamma[3], 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(a_good_value_takes_effect_at_the_next_tick_with_the_estimates_kept,
                               setup),
        cmocka_unit_test_setup(a_bad_value_is_refused_and_never_reaches_the_controller, setup),
        cmocka_unit_test_setup(on_the_reference_page_edits_are_checked_whole_when_switching_back,
                               setup),
        cmocka_unit_test_setup(xcp_reads_only_the_table, setup),
        cmocka_unit_test_setup(daq_packets_follow_the_control_frames, setup),
        cmocka_unit_test_setup(app_init_refuses_xcp_ids_that_collide, setup),
        cmocka_unit_test_setup(retune_checks_the_structure_it_keeps, setup),
        cmocka_unit_test_setup(seeds_come_from_the_random_source_not_from_the_start, setup),
        cmocka_unit_test_setup(the_epk_is_readable_where_the_a2l_says, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
