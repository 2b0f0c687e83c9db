/**
 * @file protocol.h
 * @brief The CAN protocol of firmware/comm/rbfctl.dbc: checking and assembling plant
 *        samples, and encoding the actuator and telemetry frames.
 *
 * The frame layouts come from C generated at build time from the DBC (cantools, into
 * build/gen/rbfctl_can.[ch]); this module adds what a DBC cannot say: the CRC-8, the alive
 * counter rules, sample assembly and value checks.
 *
 * A plant sample is PLANT_TIME plus PLANT_X1..PLANT_Xn with one counter value. Rules:
 * - a frame of another length than 8 is rejected (bad_length); an id that is not a plant
 *   frame of this order is rejected (unknown_id);
 * - the CRC-8 covers the id (low, high byte) and every payload byte but byte 1 (bad_crc);
 * - the counter of a new sample must be ahead of the last accepted one by 1..127 (mod 256);
 *   the same counter again, or one behind, is a repeated or stale frame (bad_counter),
 *   except after proto_rx_resync() or in a sample whose PLANT_TIME frame has the restart
 *   flag (a new plant run). A restart takes effect only when its sample completes valid:
 *   until then the old counter history stands, so a lone restart frame cannot open the
 *   door to a replayed old sample;
 * - a NaN, infinite or out-of-range value (the DBC's ranges), NStates != order, or a
 *   reserved PLANT_TIME flag set (FlagsReserved, bits 58..63: any of the six), spoils the
 *   whole sample (bad_value);
 * - a sample whose frames did not all arrive before the next counter is counted incomplete.
 * Rejected frames never reach the controller. Not reentrant for one proto_rx_t; call from
 * one context (the receive loop or the CAN interrupt's deferred handler).
 */
#ifndef PROTOCOL_H
#define PROTOCOL_H

#include <stdbool.h>
#include <stdint.h>

#include "ctl_config.h"

/** Frame ids (the DBC's; checked against the generated header in protocol.c). */
#define PROTO_ID_SYNC 0x080U
#define PROTO_ID_PLANT_TIME 0x100U
#define PROTO_ID_PLANT_X1 0x101U
#define PROTO_ID_ACTUATOR 0x180U
#define PROTO_ID_TLM_FIRST 0x200U
#define PROTO_ID_TLM_LAST 0x206U

/** PLANT_TIME flags. */
#define PROTO_FLAG_LOCKSTEP 0x01U
#define PROTO_FLAG_RESTART 0x02U

/** FW_ACTUATOR status bits. */
#define PROTO_STATUS_MAG_LIMIT 0x01U
#define PROTO_STATUS_SLEW_LIMIT 0x02U
#define PROTO_STATUS_SWITCHING 0x04U
#define PROTO_STATUS_SAFE 0x08U
#define PROTO_STATUS_FROZEN 0x10U
#define PROTO_STATUS_STALE 0x20U
#define PROTO_STATUS_JUMP 0x40U /**< CTL_FLAG_JUMP: the command moved past the slew limit
                                     this period: to u_safe at once (safe_jump), or to the
                                     nearest end of an actuator range a calibration narrowed
                                     further than one slew step from the last command */

/** A classic CAN frame. */
typedef struct {
    uint32_t id;     /**< 11-bit identifier */
    uint8_t len;     /**< data length, 0..8 */
    uint8_t data[8]; /**< payload */
} proto_frame_t;

/** Rejection counters (only increase). */
typedef struct {
    uint32_t samples;     /**< complete, accepted samples */
    uint32_t bad_crc;     /**< CRC mismatch */
    uint32_t bad_counter; /**< repeated or stale counter, or a part received twice */
    uint32_t bad_length;  /**< length != 8 */
    uint32_t bad_value;   /**< NaN/Inf/out of range/wrong NStates/reserved flag set */
    uint32_t unknown_id;  /**< not a plant frame of this order */
    uint32_t incomplete;  /**< samples abandoned with parts missing */
} proto_rx_stats_t;

/** A complete plant sample. */
typedef struct {
    uint8_t counter;          /**< alive counter of the sample */
    uint8_t flags;            /**< PROTO_FLAG_* */
    uint32_t time_us;         /**< plant sample time, us, wraps at 2^32 */
    float x[CTL_MAX_ORDER];   /**< x1..xn */
} proto_sample_t;

/** Receiver state. */
typedef struct {
    uint8_t order;
    bool have_last;
    bool resync;
    uint8_t last_counter;
    bool assembling;
    bool asm_bad;
    bool asm_restart; /**< the sample being assembled has a restart PLANT_TIME frame */
    uint8_t asm_counter;
    uint8_t asm_mask;
    proto_sample_t asm_sample;
    proto_rx_stats_t stats;
} proto_rx_t;

/** Start a receiver for plant order 1..CTL_MAX_ORDER; it accepts any first counter. */
void proto_rx_init(proto_rx_t *rx, uint8_t order);

/** Accept the next sample's counter whatever it is (after a stale fault). */
void proto_rx_resync(proto_rx_t *rx);

/**
 * Take one received frame.
 * @return true when this frame completed a sample, copied to *out; false otherwise
 *         (an incomplete sample, or a rejected frame, which is counted)
 */
bool proto_rx_frame(proto_rx_t *rx, uint32_t id, uint8_t len, const uint8_t data[],
                    proto_sample_t *out);

/** CRC-8 of a frame as the protocol defines it (over id and payload without byte 1). */
uint8_t proto_frame_crc(uint32_t id, const uint8_t data[8]);

/* Encoders. Each fills a complete 8-byte frame, with counter and CRC where the DBC has them. */
/** FW_SYNC: the period clock, with its counter and the firmware's time (us, low 32 bits). */
void proto_encode_sync(proto_frame_t *f, uint8_t counter, uint32_t time_us);
void proto_encode_actuator(proto_frame_t *f, uint8_t counter, float u, uint8_t status,
                           uint8_t echo);
void proto_encode_tlm_metric(proto_frame_t *f, float s, float s_delta);
void proto_encode_tlm_control(proto_frame_t *f, float u_c, float u_sw);
void proto_encode_tlm_theta(proto_frame_t *f, uint8_t net, uint8_t index, float value);
void proto_encode_tlm_counters(proto_frame_t *f, uint32_t rejected_inputs, uint32_t clamps,
                               uint32_t deadline_misses, uint32_t stale_faults);
void proto_encode_tlm_bus(proto_frame_t *f, const proto_rx_stats_t *s);
/** FW_TLM_TIME: the telemetry group's counter and time (us, low 32 bits). */
void proto_encode_tlm_time(proto_frame_t *f, uint8_t counter, uint32_t time_us);
void proto_encode_tlm_health(proto_frame_t *f, uint8_t fault_state, uint32_t restarts,
                             uint32_t unknown_id, uint32_t error_frames, uint32_t tx_dropped);
/* The plant's side, for the C tests (nothing in the firmware or the HAL sends these). */
void proto_encode_plant_time(proto_frame_t *f, uint8_t counter, uint32_t time_us,
                             uint8_t n_states, uint8_t flags);
void proto_encode_plant_x(proto_frame_t *f, unsigned index, uint8_t counter, float value);

#endif /* PROTOCOL_H */
