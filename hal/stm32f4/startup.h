/** @file startup.h @brief What the start-up code leaves behind: the last fault's cause. */
#ifndef STARTUP_H
#define STARTUP_H

#include <stdint.h>

#define FAULT_MAGIC 0xFA017ED0U
#define FAULT_HARD 1U
#define FAULT_MEMMANAGE 2U
#define FAULT_BUS 3U
#define FAULT_USAGE 4U
#define FAULT_UNEXPECTED_IRQ 5U

/** Written by the fault handlers into RAM that a reset does not clear. */
typedef struct {
    uint32_t magic; /**< FAULT_MAGIC when valid */
    uint32_t kind;  /**< FAULT_* */
    uint32_t cfsr;  /**< configurable fault status */
    uint32_t hfsr;  /**< hard fault status */
    uint32_t bfar;  /**< bus fault address */
} fault_record_t;

extern volatile fault_record_t fault_record;

#endif /* STARTUP_H */
