/** @file protocol.c @brief CAN protocol checks and encoders, see protocol.h. */
#include "protocol.h"

#include <string.h>

#include "crc8.h"
#include "ctl_math.h"
#include "rbfctl_can.h" /* generated from rbfctl.dbc at build time */

CTL_STATIC_ASSERT(RBFCTL_CAN_FW_SYNC_FRAME_ID == PROTO_ID_SYNC, id_sync);
CTL_STATIC_ASSERT(RBFCTL_CAN_PLANT_TIME_FRAME_ID == PROTO_ID_PLANT_TIME, id_time);
CTL_STATIC_ASSERT(RBFCTL_CAN_PLANT_X1_FRAME_ID == PROTO_ID_PLANT_X1, id_x1);
CTL_STATIC_ASSERT(RBFCTL_CAN_PLANT_X4_FRAME_ID == PROTO_ID_PLANT_X1 + 3U, id_x4);
CTL_STATIC_ASSERT(RBFCTL_CAN_FW_ACTUATOR_FRAME_ID == PROTO_ID_ACTUATOR, id_act);
CTL_STATIC_ASSERT(RBFCTL_CAN_FW_TLM_METRIC_FRAME_ID == PROTO_ID_TLM_FIRST, id_tlm0);
CTL_STATIC_ASSERT(RBFCTL_CAN_FW_TLM_TIME_FRAME_ID == PROTO_ID_TLM_LAST, id_tlm6);
CTL_STATIC_ASSERT(CTL_MAX_ORDER >= 4, four_state_frames);

uint8_t proto_frame_crc(uint32_t id, const uint8_t data[8])
{
    const uint8_t head[3] = {(uint8_t)(id & 0xFFU), (uint8_t)((id >> 8U) & 0xFFU), data[0]};
    uint8_t c = crc8_update(CRC8_INIT, head, 3U);
    c = crc8_update(c, &data[2], 6U);
    return crc8_final(c);
}

/* Finish an 8-byte frame; seal() also writes the CRC of the frames that carry one. */
static void finish(proto_frame_t *f, uint32_t id)
{
    f->id = id;
    f->len = 8U;
}

static void seal(proto_frame_t *f, uint32_t id)
{
    finish(f, id);
    f->data[1] = proto_frame_crc(id, f->data);
}

static uint16_t sat16(uint32_t v)
{
    return (v > 0xFFFFU) ? 0xFFFFU : (uint16_t)v;
}

/* ---- receive ----------------------------------------------------------------------------- */

void proto_rx_init(proto_rx_t *rx, uint8_t order)
{
    memset(rx, 0, sizeof *rx);
    rx->order = order;
    rx->resync = true;
}

void proto_rx_resync(proto_rx_t *rx)
{
    rx->resync = true;
}

/* Decode the value part of a plant frame; returns false on a value to reject. */
static bool decode_part(const proto_rx_t *rx, uint32_t id, const uint8_t data[], unsigned *part,
                        uint8_t *counter, proto_sample_t *tmp)
{
    bool ok = true;
    if (id == PROTO_ID_PLANT_TIME) {
        struct rbfctl_can_plant_time_t m;
        (void)rbfctl_can_plant_time_unpack(&m, data, 8U);
        *part = 0U;
        *counter = m.counter;
        tmp->time_us = m.time_us;
        tmp->flags = (uint8_t)((m.lockstep != 0U) ? PROTO_FLAG_LOCKSTEP : 0U) |
                     (uint8_t)((m.restart != 0U) ? PROTO_FLAG_RESTART : 0U);
        /* FlagsReserved must be 0. Not the generated _is_in_range(): cantools reads the
         * DBC's range [0|0] as no range at all and checks only value <= 63. */
        ok = (m.n_states == rx->order) && (m.flags_reserved == 0U);
    } else {
        /* PLANT_X1..X4 share one layout; the generated X1 unpacker serves all four */
        struct rbfctl_can_plant_x1_t m;
        (void)rbfctl_can_plant_x1_unpack(&m, data, 8U);
        *part = 1U + (id - PROTO_ID_PLANT_X1);
        *counter = m.counter;
        tmp->x[*part - 1U] = m.x1;
        /* Reserved must be 0, as FlagsReserved: its generated range check is none */
        ok = ctl_is_finite(m.x1) && rbfctl_can_plant_x1_x1_is_in_range(m.x1) &&
             (m.reserved == 0U);
    }
    return ok;
}

/* A restart frame may carry any counter; so may the other frames of its sample, and only
 * those: the counter history changes only when the restarted sample completes. */
static bool counter_acceptable(const proto_rx_t *rx, uint8_t counter, bool restart)
{
    const uint8_t ahead = (uint8_t)(counter - rx->last_counter);
    const bool of_restart = rx->assembling && rx->asm_restart && (counter == rx->asm_counter);
    return rx->resync || restart || of_restart || !rx->have_last ||
           ((ahead >= 1U) && (ahead <= 127U));
}

bool proto_rx_frame(proto_rx_t *rx, uint32_t id, uint8_t len, const uint8_t data[],
                    proto_sample_t *out)
{
    const bool plant_frame = (id == PROTO_ID_PLANT_TIME) ||
                             ((id >= PROTO_ID_PLANT_X1) && (id < PROTO_ID_PLANT_X1 + rx->order));
    proto_sample_t tmp;
    unsigned part = 0U;
    uint8_t counter = 0U;
    bool complete = false;

    if (!plant_frame) {
        rx->stats.unknown_id++;
        return false;
    }
    if (len != 8U) {
        rx->stats.bad_length++;
        return false;
    }
    if (proto_frame_crc(id, data) != data[1]) {
        rx->stats.bad_crc++;
        return false;
    }
    memset(&tmp, 0, sizeof tmp); /* decode_part() fills the fields of its own part */
    const bool value_ok = decode_part(rx, id, data, &part, &counter, &tmp);
    const bool restart = (part == 0U) && value_ok && ((tmp.flags & PROTO_FLAG_RESTART) != 0U);
    if (!counter_acceptable(rx, counter, restart)) {
        rx->stats.bad_counter++;
        return false;
    }
    if (rx->assembling && (counter != rx->asm_counter)) {
        rx->stats.incomplete++;
        rx->assembling = false;
    }
    if (!rx->assembling) {
        rx->assembling = true;
        rx->asm_bad = false;
        rx->asm_counter = counter;
        rx->asm_restart = false;
        rx->asm_mask = 0U;
        memset(&rx->asm_sample, 0, sizeof rx->asm_sample);
    }
    const uint8_t bit = (uint8_t)(1U << part);
    if ((rx->asm_mask & bit) != 0U) {
        rx->stats.bad_counter++; /* the same part twice */
        return false;
    }
    if (!value_ok) {
        rx->stats.bad_value++;
        rx->asm_bad = true;
    }
    rx->asm_mask |= bit;
    rx->asm_restart = rx->asm_restart || restart;
    if (value_ok) {
        if (part == 0U) {
            rx->asm_sample.time_us = tmp.time_us;
            rx->asm_sample.flags = tmp.flags;
        } else {
            rx->asm_sample.x[part - 1U] = tmp.x[part - 1U];
        }
    }
    rx->asm_sample.counter = counter;
    const uint8_t all = (uint8_t)((1U << (rx->order + 1U)) - 1U);
    if (rx->asm_mask == all) {
        rx->assembling = false;
        if (!rx->asm_bad) {
            *out = rx->asm_sample;
            rx->last_counter = counter;
            rx->have_last = true;
            rx->resync = false;
            rx->stats.samples++;
            complete = true;
        }
    }
    return complete;
}

/* ---- transmit ---------------------------------------------------------------------------- */

void proto_encode_sync(proto_frame_t *f, uint8_t counter, uint32_t time_us)
{
    struct rbfctl_can_fw_sync_t m;
    (void)rbfctl_can_fw_sync_init(&m);
    m.counter = counter;
    m.time_us = time_us;
    (void)rbfctl_can_fw_sync_pack(f->data, &m, 8U);
    seal(f, PROTO_ID_SYNC);
}

void proto_encode_actuator(proto_frame_t *f, uint8_t counter, float u, uint8_t status,
                           uint8_t echo)
{
    struct rbfctl_can_fw_actuator_t m;
    (void)rbfctl_can_fw_actuator_init(&m);
    m.counter = counter;
    m.u = u;
    m.mag_limit = ((status & PROTO_STATUS_MAG_LIMIT) != 0U) ? 1U : 0U;
    m.slew_limit = ((status & PROTO_STATUS_SLEW_LIMIT) != 0U) ? 1U : 0U;
    m.switching = ((status & PROTO_STATUS_SWITCHING) != 0U) ? 1U : 0U;
    m.safe = ((status & PROTO_STATUS_SAFE) != 0U) ? 1U : 0U;
    m.frozen = ((status & PROTO_STATUS_FROZEN) != 0U) ? 1U : 0U;
    m.stale = ((status & PROTO_STATUS_STALE) != 0U) ? 1U : 0U;
    m.safe_jump = ((status & PROTO_STATUS_JUMP) != 0U) ? 1U : 0U;
    m.echo = echo;
    (void)rbfctl_can_fw_actuator_pack(f->data, &m, 8U);
    seal(f, PROTO_ID_ACTUATOR);
}

void proto_encode_tlm_metric(proto_frame_t *f, float s, float s_delta)
{
    struct rbfctl_can_fw_tlm_metric_t m;
    m.s = s;
    m.s_delta = s_delta;
    (void)rbfctl_can_fw_tlm_metric_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_METRIC_FRAME_ID);
}

void proto_encode_tlm_control(proto_frame_t *f, float u_c, float u_sw)
{
    struct rbfctl_can_fw_tlm_control_t m;
    m.uc = u_c;
    m.usw = u_sw;
    (void)rbfctl_can_fw_tlm_control_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_CONTROL_FRAME_ID);
}

void proto_encode_tlm_theta(proto_frame_t *f, uint8_t net, uint8_t index, float value)
{
    struct rbfctl_can_fw_tlm_theta_t m;
    (void)rbfctl_can_fw_tlm_theta_init(&m);
    m.net = net;
    m.index = index;
    m.value = value;
    (void)rbfctl_can_fw_tlm_theta_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_THETA_FRAME_ID);
}

void proto_encode_tlm_counters(proto_frame_t *f, uint32_t rejected_inputs, uint32_t clamps,
                               uint32_t deadline_misses, uint32_t stale_faults)
{
    struct rbfctl_can_fw_tlm_counters_t m;
    m.rejected_inputs = sat16(rejected_inputs);
    m.clamps = sat16(clamps);
    m.deadline_misses = sat16(deadline_misses);
    m.stale_faults = sat16(stale_faults);
    (void)rbfctl_can_fw_tlm_counters_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_COUNTERS_FRAME_ID);
}

void proto_encode_tlm_bus(proto_frame_t *f, const proto_rx_stats_t *s)
{
    struct rbfctl_can_fw_tlm_bus_t m;
    m.bad_crc = sat16(s->bad_crc);
    m.bad_counter = sat16(s->bad_counter);
    m.bad_length = sat16(s->bad_length);
    m.bad_value = sat16(s->bad_value);
    (void)rbfctl_can_fw_tlm_bus_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_BUS_FRAME_ID);
}

void proto_encode_tlm_health(proto_frame_t *f, uint8_t fault_state, uint32_t restarts,
                             uint32_t unknown_id, uint32_t error_frames, uint32_t tx_dropped)
{
    struct rbfctl_can_fw_tlm_health_t m;
    m.fault_state = fault_state;
    m.restarts = (restarts > 0xFFU) ? 0xFFU : (uint8_t)restarts;
    m.unknown_id = sat16(unknown_id);
    m.error_frames = sat16(error_frames);
    m.tx_dropped = sat16(tx_dropped);
    (void)rbfctl_can_fw_tlm_health_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_HEALTH_FRAME_ID);
}

void proto_encode_tlm_time(proto_frame_t *f, uint8_t counter, uint32_t time_us)
{
    struct rbfctl_can_fw_tlm_time_t m;
    (void)rbfctl_can_fw_tlm_time_init(&m);
    m.counter = counter;
    m.time_us = time_us;
    (void)rbfctl_can_fw_tlm_time_pack(f->data, &m, 8U);
    finish(f, RBFCTL_CAN_FW_TLM_TIME_FRAME_ID);
}

void proto_encode_plant_time(proto_frame_t *f, uint8_t counter, uint32_t time_us,
                             uint8_t n_states, uint8_t flags)
{
    struct rbfctl_can_plant_time_t m;
    m.counter = counter;
    m.crc = 0U;
    m.time_us = time_us;
    m.n_states = n_states;
    m.lockstep = ((flags & PROTO_FLAG_LOCKSTEP) != 0U) ? 1U : 0U;
    m.restart = ((flags & PROTO_FLAG_RESTART) != 0U) ? 1U : 0U;
    m.flags_reserved = (uint8_t)(flags >> 2U); /* the test encoder may send reserved bits */
    (void)rbfctl_can_plant_time_pack(f->data, &m, 8U);
    seal(f, PROTO_ID_PLANT_TIME);
}

void proto_encode_plant_x(proto_frame_t *f, unsigned index, uint8_t counter, float value)
{
    struct rbfctl_can_plant_x1_t m;
    (void)rbfctl_can_plant_x1_init(&m);
    m.counter = counter;
    m.x1 = value;
    (void)rbfctl_can_plant_x1_pack(f->data, &m, 8U);
    seal(f, PROTO_ID_PLANT_X1 + index);
}
