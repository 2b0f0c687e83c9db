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
 * one the command goes to u_safe, FW_ACTUATOR says PROTO_STATUS_STALE, the fault is counted,
 * and the next fresh sample (any counter) clears it. A plant sample time that goes backwards
 * (a restarted plant, or the PLANT_TIME restart flag) starts a new time base: the reference
 * restarts with the plant, the controller's clock keeps increasing.
 * Not reentrant for one app_t: call app_on_frame() and app_tick() from one context, or guard.
 */
#ifndef APP_H
#define APP_H

#include <stdbool.h>
#include <stdint.h>

#include "ctl.h"
#include "protocol.h"
#include "reference.h"

/** Largest number of frames one tick queues (actuator, sync and a telemetry group of 7). */
#define APP_MAX_TX 9U

/** Fault state reported in FW_TLM_HEALTH. */
typedef enum {
    APP_RUNNING = 0, /**< fresh samples arrive */
    APP_WAITING = 1, /**< no sample yet since start */
    APP_STALE = 2    /**< no fresh sample for stale_periods ticks: u = u_safe */
} app_state_t;

/** Everything the application is configured with (PARAMS.json). */
typedef struct {
    ctl_params_t ctl;          /**< the controller */
    reference_t ref;           /**< the reference trajectory */
    uint16_t stale_periods;    /**< ticks without a fresh sample before the stale fault, >= 1 */
    uint16_t telemetry_divider; /**< a telemetry group every N ticks, >= 1 */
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
    uint32_t tlm_count;
    uint8_t theta_cursor;
    app_hal_stats_t hal;     /**< written by the HAL */
    proto_frame_t tx[APP_MAX_TX];
    unsigned n_tx;
} app_t;

/** Validate the configuration and start; CTL_OK or the ctl_init() / CTL_ERR_* code. */
ctl_status_t app_init(app_t *a, const app_config_t *cfg);

/** One received frame; true when it completed a fresh sample (lockstep: tick now). */
bool app_on_frame(app_t *a, uint32_t id, uint8_t len, const uint8_t data[]);

/** One control period (see the file comment). Queues FW_ACTUATOR and, every
 *  telemetry_divider ticks, the telemetry group. */
void app_tick(app_t *a);

/** app_tick() and then FW_SYNC with the firmware's time fw_time_us (us, low 32 bits),
 *  queued right behind FW_ACTUATOR: the real-time period clock (see the file comment). */
void app_tick_sync(app_t *a, uint32_t fw_time_us);

/** Move up to max queued frames to out; returns how many. */
unsigned app_take_tx(app_t *a, proto_frame_t out[], unsigned max);

#endif /* APP_H */
