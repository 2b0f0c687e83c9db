/**
 * @file frame_queue.h
 * @brief Single-producer single-consumer queue of CAN frames between the bxCAN receive
 *        interrupt (producer) and the control tick (consumer). No locks: on a single core the
 *        volatile indices are written after the frame they publish. Portable C99 (tested on
 *        the host).
 */
#ifndef FRAME_QUEUE_H
#define FRAME_QUEUE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal_can.h"

/** Slots; a power of two. 32 frames = 6 samples of the order-4 protocol. */
#define FRAME_QUEUE_LEN 32U

typedef struct {
    volatile hal_can_frame_t slot[FRAME_QUEUE_LEN];
    volatile uint32_t head; /**< written by the producer only */
    volatile uint32_t tail; /**< written by the consumer only */
} frame_queue_t;

/** Empty the queue (not while either side runs). */
void frame_queue_reset(frame_queue_t *q);

/** Producer: add a frame; false (nothing added) when full. */
bool frame_queue_push(frame_queue_t *q, const hal_can_frame_t *f);

/** Consumer: take the oldest frame; false when empty. */
bool frame_queue_pop(frame_queue_t *q, hal_can_frame_t *f);

/** Frames waiting (either side). */
uint32_t frame_queue_count(const frame_queue_t *q);

#endif /* FRAME_QUEUE_H */
