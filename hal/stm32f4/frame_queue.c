/** @file frame_queue.c @brief SPSC CAN frame queue (see frame_queue.h). */
#include "frame_queue.h"

#include "ctl_config.h"

CTL_STATIC_ASSERT((FRAME_QUEUE_LEN & (FRAME_QUEUE_LEN - 1U)) == 0U, frame_queue_power_of_two);

void frame_queue_reset(frame_queue_t *q)
{
    q->head = 0U;
    q->tail = 0U;
}

uint32_t frame_queue_count(const frame_queue_t *q)
{
    return q->head - q->tail; /* free-running indices: wraps correctly */
}

bool frame_queue_push(frame_queue_t *q, const hal_can_frame_t *f)
{
    const uint32_t head = q->head;
    if ((head - q->tail) >= FRAME_QUEUE_LEN) {
        return false;
    }
    volatile hal_can_frame_t *s = &q->slot[head & (FRAME_QUEUE_LEN - 1U)];
    s->id = f->id;
    s->len = f->len;
    for (unsigned i = 0U; i < 8U; i++) {
        s->data[i] = f->data[i];
    }
    q->head = head + 1U; /* publish after the frame is written */
    return true;
}

bool frame_queue_pop(frame_queue_t *q, hal_can_frame_t *f)
{
    const uint32_t tail = q->tail;
    if (q->head == tail) {
        return false;
    }
    const volatile hal_can_frame_t *s = &q->slot[tail & (FRAME_QUEUE_LEN - 1U)];
    f->id = s->id;
    f->len = s->len;
    for (unsigned i = 0U; i < 8U; i++) {
        f->data[i] = s->data[i];
    }
    q->tail = tail + 1U; /* release the slot after it is read */
    return true;
}
