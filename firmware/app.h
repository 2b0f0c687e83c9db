/**
 * @file app.h
 * @brief The firmware application: plant samples in over CAN, the controller, the actuator
 *        command and telemetry out, the stale-state fault. The same code on Linux and the MCU.
 *
 * The HAL calls app_on_frame() for every received frame and, once per control period on
 * its timer (real time), app_tick_sync(); or app_tick() when a sample completes and when a
 * lockstep time-out passes (lockstep, where the plant is the time master). Then it sends
 * the frames app_take_tx() hands out, in order.
 *
 * Real time, the firmware is the time master: each tick sends FW_ACTUATOR and then FW_SYNC.
 * The plant samples on FW_SYNC k and answers with sample k, which tick k + 1 controls; the
 * plant has a whole period to answer, and the phase of the two clocks cannot drift:
 *
 *     firmware tick:   k                       k + 1                   k + 2
 *     bus:             |ACT(k-1) SYNC(k)       |ACT(k) SYNC(k+1)       |
 *     plant:              x(t_k) -> SAMPLE(k)     x(t_k+1) -> SAMPLE(k+1)
 *     controlled:                              sample k -> u(k)        sample k+1 -> u(k+1)
 *
 * Per tick: a fresh sample is controlled: the reference y_d^(0..n) is computed at the sample's
 * time, ctl_step() runs, and FW_ACTUATOR carries u, the status bits and the sample's counter.
 * Without a fresh sample the last command is held; after stale_periods ticks in a row without
 * one the safe output runs (ctl_safe_step: the command held for safe_hold_periods more ticks,
 * then moved to u_safe at the slew limit; at once with safe_jump), FW_ACTUATOR says
 * PROTO_STATUS_SAFE and PROTO_STATUS_STALE, the fault is counted, and the next fresh sample
 * (any counter) clears it. That sample re-enters without a jump (reentry.h): the reference
 * becomes y_d plus a blend that starts at the plant's own state (e = 0, S = 0 there) and
 * decays at lambda, the estimates are kept, the discrete switching action's history starts
 * again, and the command moves from the safe output's at the slew limit. Before the first sample the command is u_safe. A plant sample
 * time that goes backwards (a restarted plant, or the PLANT_TIME restart flag) starts a new
 * time base: the reference restarts with the plant, the controller's clock keeps increasing.
 * Not reentrant for one app_t: call app_on_frame() and app_tick() from one context, or guard.
 */
#ifndef APP_H
#define APP_H

#include <stdbool.h>
#include <stdint.h>

#include "ctl.h"
#include "protocol.h"
#include "reentry.h"
#include "reference.h"
#include "tuning.h"
#include "xcp.h"

/** Largest number of frames one tick queues: actuator, sync, a telemetry group of 7, the DAQ
 *  packets of the period's event and an XCP response. */
#define APP_MAX_TX (9U + XCP_MAX_ODT + 1U)

/** Default XCP identifiers (master -> slave, slave -> master): low priority, after the
 *  protocol's own frames. */
#define APP_XCP_ID_CMD 0x7F0U
#define APP_XCP_ID_RES 0x7F1U

/** Fault state reported in FW_TLM_HEALTH. */
typedef enum {
    APP_RUNNING = 0, /**< fresh samples arrive */
    APP_WAITING = 1, /**< no sample yet since start */
    APP_STALE = 2    /**< no fresh sample for stale_periods ticks: the safe output runs
                          (held, then to u_safe at the slew limit; see ctl_safe_step) */
} app_state_t;

/** FW_TLM_HEALTH's FaultState while app_t.two_sources holds (the app_state_t values are
 *  0..2): samples arrive from two sources (see APP_SOURCES_WINDOW). */
#define APP_FAULT_TWO_SOURCES 3U

/**
 * The two-sources fault. Two producers of plant samples on one bus (two plants, or a second
 * HIL run's) interleave their counters and times: the lagging one's frames are stale or
 * repeated counters (proto_rx_stats_t.bad_counter), and a time that goes back and forth reads
 * as plant restarts. One plant does neither at a rate: it restarts once when it starts (not
 * counted: the first sample has no time before it; nor its first sample resent with
 * PROTO_FLAG_RESTART at the same time until it is answered, which under load takes many
 * periods) and once per restart of its own process (seconds apart); a lost or corrupted frame is an incomplete sample or a CRC reject, not a
 * counter fault; a frame received twice (CAN's rare double reception) is one bad_counter.
 * Two producers at one rate give n + 1 bad_counter per period (every frame of the lagging
 * one), or a restart per period.
 *
 * So source events = bad_counter + restarts (app_t.source_restarts) are counted in windows of APP_SOURCES_WINDOW
 * ticks; more than APP_SOURCES_MAX_EVENTS in one window starts the fault (app_t.two_sources,
 * counted in app_t.source_faults). At a second producer of an order-2 plant that takes at most 4
 * periods of a window, and a window at 1 kHz is 0.1 s, at the emulated kernel's 25 Hz 4 s.
 * In the fault the safe output runs as in the stale fault (held, then to u_safe at the slew
 * limit), FW_ACTUATOR says PROTO_STATUS_SAFE and echoes each sample's counter (so that a
 * lockstep plant keeps running, on the safe command), FW_TLM_HEALTH's FaultState is
 * APP_FAULT_TWO_SOURCES; app_t.state keeps what it was (so the MCU's console and XCP read
 * the same states as before), and stale ticks do not count meanwhile. At the end of each
 * window in the fault the receiver takes the next counter whatever it is (proto_rx_resync:
 * the producer that stays may be the one whose counters were behind); a whole window without
 * a source event ends the fault (two or three windows after the second producer stops: the
 * move to the remaining one's time base counts one restart), and the next fresh sample then
 * re-enters as after a stale fault (bumpless, reentry.h).
 */
#define APP_SOURCES_WINDOW 100U
/** More source events than this in one window of APP_SOURCES_WINDOW ticks: two sources. */
#define APP_SOURCES_MAX_EVENTS 10U

/** The XCP slave's configuration (xcp.h). */
typedef struct {
    bool enabled;           /**< answer XCP on id_cmd */
    uint32_t id_cmd;        /**< 11-bit, not one of the protocol's ids */
    uint32_t id_res;        /**< 11-bit, not one of the protocol's ids, != id_cmd */
    bool secret_set;        /**< without a secret, calibration and DAQ stay locked */
    uint8_t secret[SIPHASH_KEY_LEN]; /**< the seed & key secret */
    uint32_t bitrate;       /**< bit/s of the bus, for the DAQ budget, > 0 */
    uint8_t max_load_pct;   /**< bus load DAQ may bring the total to, 1..100 */
    uint16_t lockout_ms;    /**< milliseconds GET_SEED is refused after a wrong key */
    /** The HAL's monotonic clock in microseconds (hal_time_us): the lock-out after a wrong
     *  key and the seeds run on it, not on the plant's samples. Required when enabled. */
    uint64_t (*clock_us)(void);
    /** The HAL's random source (hal_random): n bytes of this start into out, for seeds that
     *  never come back after a restart. Required when enabled. */
    void (*random)(uint8_t out[], unsigned n);
    /** The image's build identity, NUL-terminated (its EPK: the A2L's MOD_PAR EPK must
     *  match it; readable over XCP as app_t.epk). NULL: an empty one. */
    const char *epk;
} app_xcp_config_t;

/** Bytes of app_t.epk, the NUL included. */
#define APP_EPK_LEN 48U

/** Everything the application is configured with (PARAMS.json, and XCP from the HAL). */
typedef struct {
    ctl_params_t ctl;          /**< the controller */
    reference_t ref;           /**< the reference trajectory */
    uint16_t stale_periods;    /**< ticks without a fresh sample before the stale fault, >= 1 */
    uint16_t telemetry_divider; /**< a telemetry group every N ticks, >= 1 */
    app_xcp_config_t xcp;      /**< the XCP slave (all zero: off) */
} app_config_t;

/** Counters the HAL reports into the application for telemetry. */
typedef struct {
    uint32_t deadline_misses; /**< periods the loop overran */
    uint32_t error_frames;    /**< CAN error frames seen */
    uint32_t tx_dropped;      /**< frames the driver could not queue */
} app_hal_stats_t;

/** Application state (caller-owned). */
typedef struct {
    reference_t ref;            /**< from the configuration */
    uint16_t stale_periods;     /**< from the configuration */
    uint16_t telemetry_divider; /**< from the configuration */
    ctl_t ctl;                  /**< the controller; its parameters live in ctl.p only */
    proto_rx_t rx;
    proto_sample_t latest;   /**< last complete sample */
    bool fresh;              /**< latest not yet controlled */
    app_state_t state;
    uint32_t missing;        /**< ticks in a row without a fresh sample */
    uint64_t t_offset_us;    /**< controller clock = plant time + offset */
    uint64_t t_ctl_us;       /**< controller clock of the last controlled sample */
    uint64_t plant_epoch_us; /**< 2^32 wraps of the plant time in the current run */
    uint32_t last_plant_us;  /**< last plant sample time */
    bool have_time;
    float u;                 /**< command being applied */
    uint8_t status;          /**< PROTO_STATUS_* of the last command */
    uint8_t echo;            /**< counter of the sample u answers */
    uint8_t tx_counter;      /**< alive counter of FW_ACTUATOR */
    uint8_t sync_counter;    /**< counter of the next FW_SYNC */
    uint32_t tick_time_us;   /**< time of this tick for FW_TLM_TIME (see the DBC) */
    ctl_output_t out;        /**< last controller output */
    uint32_t ticks;
    uint32_t controlled;     /**< ticks that ran the controller */
    uint32_t stale_faults;   /**< entries into APP_STALE */
    uint32_t recoveries;     /**< exits from APP_STALE */
    uint32_t restarts;       /**< plant restarts seen */
    uint32_t source_restarts; /**< restarts that count as source events: not a restart
                                   sample resent at the same time after a restart sample */
    bool last_restart;       /**< the last sample had PROTO_FLAG_RESTART */
    bool two_sources;        /**< the two-sources fault holds (see APP_SOURCES_WINDOW) */
    uint32_t source_faults;  /**< entries into the two-sources fault */
    uint32_t source_events;  /**< bad_counter + source_restarts at the start of this window */
    uint32_t tlm_count;
    uint8_t theta_cursor;
    app_hal_stats_t hal;     /**< written by the HAL */
    float yd[CTL_MAX_ORDER + 1]; /**< the reference y_d^(0..n) of the last controlled sample
                                      (with the re-entry blend while one runs) */
    bool rejoin;             /**< the next controlled sample ends a stale fault */
    reentry_t reentry;       /**< the bumpless re-entry blend (reentry.h) */
    bool xcp_on;             /**< the XCP slave answers */
    xcp_t xcp;
    uint64_t (*xcp_clock)(void); /**< from the configuration (app_xcp_config_t.clock_us) */
    char epk[APP_EPK_LEN];   /**< the build identity (app_xcp_config_t.epk), NUL-padded */
    ctl_tuning_t cal;        /**< calibration working page (XCP page 1) */
    ctl_tuning_t cal_ref;    /**< calibration reference page (page 0): the configuration */
    bool cal_pending;        /**< a calibration waits for the next period */
    uint8_t cal_page;        /**< the page the controller runs on (0 or 1) */
    uint32_t cal_applied;    /**< calibrations that took effect */
    proto_frame_t tx[APP_MAX_TX];
    unsigned n_tx;
} app_t;

/** Validate the configuration and start; CTL_OK or the ctl_init() / CTL_ERR_* code
 *  (CTL_ERR_APP_CONFIG also for an XCP configuration that cannot work). */
ctl_status_t app_init(app_t *a, const app_config_t *cfg);

/** One received frame; true when it completed a fresh sample (lockstep: tick now). An XCP
 *  command is answered at once (the response is queued for app_take_tx()). Calibration
 *  (XCP DOWNLOAD, SET_CAL_PAGE): the working page changes only if ctl_tuning_check() accepts
 *  the whole tuning with the new bytes (else ERR_OUT_OF_RANGE, nothing changed); it takes
 *  effect, all at once, at the start of the next tick, before the controller runs. While the
 *  controller runs on the reference page, DOWNLOAD edits the working page unchecked, and
 *  SET_CAL_PAGE to the working page checks it whole. */
bool app_on_frame(app_t *a, uint32_t id, uint8_t len, const uint8_t data[]);

/** One control period (see the file comment). Queues FW_ACTUATOR and, every
 *  telemetry_divider ticks, the telemetry group; then the XCP event's DAQ packets. */
void app_tick(app_t *a);

/** app_tick() and then FW_SYNC with the firmware's time fw_time_us (us, low 32 bits),
 *  queued right behind FW_ACTUATOR: the real-time period clock (see the file comment). */
void app_tick_sync(app_t *a, uint32_t fw_time_us);

/** Move up to max queued frames to out; returns how many. */
unsigned app_take_tx(app_t *a, proto_frame_t out[], unsigned max);

#endif /* APP_H */
