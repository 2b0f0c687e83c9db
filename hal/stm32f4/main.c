/**
 * @file main.c
 * @brief The firmware on the STM32F405/407: clock tree, console, watchdog, the control tick
 *        in the SysTick interrupt, CAN through the bxCAN driver, and a main loop that feeds the
 *        watchdog, prints a status line per second and brings the CAN back when it is down.
 *
 * Safe state: whenever no fresh plant sample arrives (CAN down, bus silent, bad frames) the
 * application's stale fault runs the safe output (app.h: the command held, then moved to
 * u_safe at the slew limit); before the first sample it is u_safe. When the CAN controller
 * does not come up at all the tick still runs, the console says why, and the driver is
 * retried once per second. A configuration the controller rejects halts in a loop that keeps
 * feeding the watchdog and never sends. A stopped timer stops the feeding, and the watchdog
 * resets the MCU.
 */
#include <stdbool.h>
#include <stdint.h>

#include "app.h"
#include "app_bridge.h"
#include "board.h"
#include "build_id.h"
#include "clock.h"
#include "console.h"
#include "fw_config.h"
#include "hal_can.h"
#include "hal_random.h"
#include "hal_stm32f4.h"
#include "hal_timer.h"
#include "iwdg.h"
#include "startup.h"
#include "version.h"

/* The application, global so that the ELF's symbols give its address: the XCP addresses are
 * its bytes' own (app_xcp.h), as the A2L holds them, and a2ltool --update finds it. */
app_t rbfctl_app;

/* The image's build identity, the A2L's EPK (RBFCTL_BUILD_ID: a hash of the sources and the
 * configuration, made by the Makefile). */
const char rbfctl_epk[] = "rbfctl " RBFCTL_VERSION " stm32f4 " RBFCTL_BUILD_ID;
/* all of it fits app_t.epk, which XCP reads: the A2L's EPK is the whole string */
CTL_STATIC_ASSERT(sizeof rbfctl_epk <= APP_EPK_LEN, epk_fits_app_t);
static clock_tree_t clk;

/* The control tick, in the SysTick interrupt: frames in, one period of the application, frames
 * out, FW_SYNC behind the command (the firmware is the time master, see app.h). A closed CAN
 * channel only means no frames: the application's stale fault then runs the safe output. */
static void control_tick(void *ctx)
{
    app_t *a = (app_t *)ctx;
    (void)app_bridge_drain(a, false, APP_BRIDGE_FRAMES_PER_TICK);
    app_bridge_hal_stats(a);
    app_tick_sync(a, (uint32_t)hal_time_us()); /* FW_SYNC: the plant's period clock */
    app_bridge_send(a);
}

static void put_line(const char *a, const char *b)
{
    console_puts(a);
    console_puts(b);
    console_puts("\r\n");
}

static void put_hex(uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    char buf[11] = "0x00000000";
    for (unsigned i = 0U; i < 8U; i++) {
        buf[9U - i] = digits[(v >> (4U * i)) & 0xFU];
    }
    console_puts(buf);
}

static void report_boot(bool watchdog_reset, hal_status_t clock_status)
{
    console_puts("\r\nrbfctl firmware, STM32F405/407 (Cortex-M4F)\r\n");
    put_line("reset: ", watchdog_reset ? "by the independent watchdog" : "power-on, pin or software");
    if (fault_record.magic == FAULT_MAGIC) {
        console_puts("previous run ended in fault ");
        console_u32(fault_record.kind);
        console_puts(" (1 hard, 2 memmanage, 3 bus, 4 usage, 5 unexpected irq), CFSR ");
        put_hex(fault_record.cfsr);
        console_puts(" HFSR ");
        put_hex(fault_record.hfsr);
        console_puts(" BFAR ");
        put_hex(fault_record.bfar);
        console_puts("\r\n");
        fault_record.magic = 0U;
    }
    if (clock_status == HAL_OK) {
        console_puts("clock: 168 MHz from the HSE (APB1 42 MHz, APB2 84 MHz)\r\n");
    } else {
        put_line(hal_last_error(), "");
    }
}

static const char *state_name(app_state_t s)
{
    switch (s) {
    case APP_RUNNING:
        return "running";
    case APP_WAITING:
        return "waiting";
    case APP_STALE:
        return "stale";
    default:
        return "?";
    }
}

/* One line per second; the fields are a snapshot of words the tick writes. */
static void report_status(uint32_t seconds, bool can_up)
{
    hal_timer_stats_t ts;
    hal_can_stats_t cs;
    hal_timer_stats(&ts);
    hal_can_stats(&cs);
    const app_state_t st = rbfctl_app.state;
    console_puts("status: t=");
    console_u32(seconds);
    console_puts(" s ticks=");
    console_u32(rbfctl_app.ticks);
    console_puts(" controlled=");
    console_u32(rbfctl_app.controlled);
    console_puts(" state=");
    console_puts(state_name(st));
    console_puts(" u=");
    console_f4(rbfctl_app.u);
    console_puts((st == APP_RUNNING) ? "" : " (u_safe)");
    console_puts(" can=");
    console_puts(can_up ? "up" : "down");
    console_puts(" rx=");
    console_u32(cs.rx_frames);
    console_puts(" tx=");
    console_u32(cs.tx_frames);
    console_puts(" tx_dropped=");
    console_u32(cs.tx_dropped);
    console_puts(" bus_off=");
    console_u32(cs.bus_off);
    console_puts(" overruns=");
    console_u32(ts.overruns);
    console_puts(" late_us p50=");
    console_u32(ts.late_p50_us);
    console_puts(" p99=");
    console_u32(ts.late_p99_us);
    console_puts(" max=");
    console_u32(ts.late_max_us);
    console_puts("\r\n");
}

static bool open_can(void)
{
    /* The plant's id block 0x100-0x17F (ids the protocol does not know are counted there),
     * and the XCP commands. */
    const hal_can_filter_t filters[2] = {{PROTO_ID_PLANT_TIME, 0x780U},
                                         {fw_config.xcp.id_cmd, 0x7FFU}};
    if (hal_can_open("can1", filters, fw_config.xcp.enabled ? 2U : 1U) == HAL_OK) {
        console_puts("can: bxCAN up, ");
        console_u32(BOARD_CAN_BITRATE / 1000U);
        console_puts(" kbit/s\r\n");
        return true;
    }
    put_line("can: ", hal_last_error());
    return false;
}

int main(void)
{
    const bool watchdog_reset = iwdg_caused_last_reset();
    const hal_status_t clock_status = clock_init(&clk);
    hal_stm32f4_init(&clk);
    console_init(clk.pclk2_hz);
    report_boot(watchdog_reset, clock_status);

    const ctl_status_t st = app_init(&rbfctl_app, &fw_config);
    if (iwdg_start(BOARD_WATCHDOG_MS) != HAL_OK) {
        put_line(hal_last_error(), "");
    }
    if (st != CTL_OK) {
        put_line("config: rejected by the controller: ", ctl_status_str(st));
        console_puts("halted in the safe state: nothing is sent\r\n");
        for (;;) {
            iwdg_feed();
            __asm__ volatile("wfi");
        }
    }
    const uint32_t period_us = (uint32_t)(fw_config.ctl.ts_s * 1.0e6f + 0.5f);
    console_puts("config: ");
    console_puts(fw_config_source);
    console_puts(", order ");
    console_u32(fw_config.ctl.order);
    console_puts(", period ");
    console_u32(period_us);
    console_puts(" us, stale after ");
    console_u32(fw_config.stale_periods);
    console_puts(" periods\r\n");
    put_line("xcp: EPK ", rbfctl_epk);
    put_line("xcp: seeds from ", hal_random_source());

    hal_timer_on_tick(control_tick, &rbfctl_app);
    if (hal_timer_start(period_us) != HAL_OK) {
        put_line(hal_last_error(), "; no control tick, the watchdog will reset");
        for (;;) {
            __asm__ volatile("wfi");
        }
    }
    bool can_up = open_can();
    if (!can_up) {
        console_puts("safe state: u = u_safe, no actuator frames; the control tick runs and "
                     "the CAN is retried every second\r\n");
    }
    const uint32_t ticks_per_s = (1000000U + period_us / 2U) / period_us;
    uint32_t ticks = 0U;
    uint32_t seconds = 0U;
    for (;;) {
        if (hal_timer_wait() != HAL_OK) {
            put_line(hal_last_error(), "; waiting for the watchdog");
            for (;;) {
                __asm__ volatile("wfi");
            }
        }
        iwdg_feed(); /* only after a period ended: a stopped tick stops the feeding */
        ticks++;
        if (ticks >= ticks_per_s) {
            ticks = 0U;
            seconds++;
            report_status(seconds, can_up);
            if (!can_up) {
                can_up = open_can();
            }
        }
    }
}
