/**
 * @file hal_can.h
 * @brief HAL interface: one classic CAN channel. Implemented by hal/linux/hal_can.c
 *        (SocketCAN raw socket) and hal/stm32f4/hal_can.c (register-level bxCAN, CAN1).
 *
 * All calls are non-blocking except hal_can_wait() and, on the MCU, hal_can_open() (bounded
 * waits of 10 ms). Error frames and dropped frames are counted, never returned as data. Not
 * reentrant. Linux: one caller, the main loop (the tick runs in it). MCU: hal_can_open() and
 * hal_can_close() from the main loop, receive and send from the control tick (the SysTick
 * interrupt); hal_can_stats() from either (a snapshot of counters).
 */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include <stdint.h>

#include "hal_status.h"

/** A classic CAN 2.0A data frame. */
typedef struct {
    uint32_t id;     /**< 11-bit identifier */
    uint8_t len;     /**< 0..8 */
    uint8_t data[8];
} hal_can_frame_t;

/** An acceptance filter: a frame is received when (id & mask) == (filter id & mask). */
typedef struct {
    uint32_t id;
    uint32_t mask; /**< 0x7FF: exactly id */
} hal_can_filter_t;

/** Driver counters: they only increase, across close and re-open too. */
typedef struct {
    uint32_t rx_frames;    /**< data frames received and returned */
    uint32_t tx_frames;    /**< frames queued for transmission */
    uint32_t error_frames; /**< error frames (bus errors, controller problems) */
    uint32_t bus_off;      /**< bus-off events */
    uint32_t tx_dropped;   /**< frames not queued: driver queue full (ENOBUFS) or error */
    uint32_t rx_errors;    /**< failed reads (MCU: frames the filters should not have let in) */
    uint32_t rx_overruns;  /**< received frames lost to a full queue: the driver's queue or
                                the FIFO (MCU), the socket's receive queue (Linux, SO_MEMINFO) */
    uint8_t tx_error_counter; /**< the controller's TEC now (MCU; Linux: last error frame's) */
    uint8_t rx_error_counter; /**< the controller's REC now (MCU; Linux: last error frame's) */
} hal_can_stats_t;

/**
 * Open the channel and receive only standard data frames that pass one of the filters.
 * @param channel  interface name (Linux: "vcan0", "can0"); ignored where there is one channel
 * @param filters  acceptance filters; n_filters 1..16 (Linux), 1..14 (bxCAN)
 * @return HAL_OK, HAL_ERR_ARG, HAL_ERR_NO_CAN (no CAN support), HAL_ERR_NO_INTERFACE,
 *         HAL_ERR_IO, HAL_ERR_TIMEOUT (MCU: the controller did not acknowledge a mode change
 *         within 10 ms); hal_last_error() then says what to do
 */
hal_status_t hal_can_open(const char *channel, const hal_can_filter_t filters[],
                          unsigned n_filters);

/** Take one received data frame: 1 = *f filled, 0 = none waiting, < 0 = hal_status_t error
 *  (HAL_ERR_IO when the channel is not open). */
int hal_can_receive(hal_can_frame_t *f);

/** Queue one frame: HAL_OK, or HAL_ERR_TX_FULL, HAL_ERR_ARG (MCU: id > 0x7FF or len > 8;
 *  Linux keeps the low 11 bits of the id and at most 8 bytes), HAL_ERR_IO (not open, or the
 *  write failed); every failure is counted in tx_dropped. */
hal_status_t hal_can_send(const hal_can_frame_t *f);

/** Wait until a frame can be read or timeout_us passes: HAL_OK or HAL_ERR_TIMEOUT. */
hal_status_t hal_can_wait(uint32_t timeout_us);

/** Current counters. */
void hal_can_stats(hal_can_stats_t *s);

/** Close the channel (safe to call when not open). */
void hal_can_close(void);

#endif /* HAL_CAN_H */
