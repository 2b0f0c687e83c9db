/**
 * @file hal_status.h
 * @brief Result codes shared by the HAL interfaces, and the last error's text.
 */
#ifndef HAL_STATUS_H
#define HAL_STATUS_H

/** 0 is success; negative values name the failure. */
typedef enum {
    HAL_OK = 0,
    HAL_ERR_ARG = -1,          /**< bad argument */
    HAL_ERR_NO_CAN = -2,       /**< no CAN support (Linux: no SocketCAN in the kernel) */
    HAL_ERR_NO_INTERFACE = -3, /**< the named interface does not exist or is down */
    HAL_ERR_IO = -4,           /**< a driver or system call failed */
    HAL_ERR_TIMEOUT = -5,      /**< nothing happened in time (also: hardware did not answer) */
    HAL_ERR_TX_FULL = -6,      /**< transmit queue full, frame dropped */
    HAL_ERR_NOT_PERMITTED = -7 /**< a privilege is missing (real-time priority, memory lock) */
} hal_status_t;

/** Human-readable text of the last failure, with what to do about it. Never NULL. */
const char *hal_last_error(void);

#endif /* HAL_STATUS_H */
