/**
 * @file ctl_batch.h
 * @brief The batched SIL's instances (ctl_batch.c), shared with the chunk loop
 *        (ctl_chunk.c). Host-side only, internal to libctl_sil.so.
 */
#ifndef CTL_BATCH_H
#define CTL_BATCH_H

#include "app.h"

/** One run: the firmware's controller and its own copy of the reference. */
typedef struct {
    ctl_t ctl;
    reference_t ref;
} instance_t;

/** count runs of one controller file. */
typedef struct {
    unsigned count;
    int shared_ref;   /**< no run has amplitudes of its own: one reference for all */
    instance_t run[]; /**< count instances */
} batch_t;

#endif /* CTL_BATCH_H */
