/** @file test_frame_queue.c @brief The receive queue between the CAN interrupt and the tick. */
#include "test_common.h"

#include "frame_queue.h"

static hal_can_frame_t frame(uint32_t id, uint8_t b0)
{
    hal_can_frame_t f = {id, 8U, {b0, 1, 2, 3, 4, 5, 6, 7}};
    return f;
}

static void fifo_order_and_content(void **state)
{
    (void)state;
    static frame_queue_t q;
    frame_queue_reset(&q);
    hal_can_frame_t out;
    assert_false(frame_queue_pop(&q, &out));
    for (uint8_t i = 0U; i < 5U; i++) {
        const hal_can_frame_t f = frame(0x100U + i, i);
        assert_true(frame_queue_push(&q, &f));
    }
    assert_int_equal(frame_queue_count(&q), 5);
    for (uint8_t i = 0U; i < 5U; i++) {
        assert_true(frame_queue_pop(&q, &out));
        assert_int_equal(out.id, 0x100U + i);
        assert_int_equal(out.len, 8);
        assert_int_equal(out.data[0], i);
        assert_int_equal(out.data[7], 7);
    }
    assert_false(frame_queue_pop(&q, &out));
}

static void full_queue_refuses_and_keeps_the_oldest(void **state)
{
    (void)state;
    static frame_queue_t q;
    frame_queue_reset(&q);
    for (uint32_t i = 0U; i < FRAME_QUEUE_LEN; i++) {
        const hal_can_frame_t f = frame(i, (uint8_t)i);
        assert_true(frame_queue_push(&q, &f));
    }
    const hal_can_frame_t extra = frame(0x7FFU, 0xEEU);
    assert_false(frame_queue_push(&q, &extra));
    hal_can_frame_t out;
    assert_true(frame_queue_pop(&q, &out));
    assert_int_equal(out.id, 0);
    assert_true(frame_queue_push(&q, &extra)); /* one slot free again */
}

static void indices_wrap_around_uint32(void **state)
{
    (void)state;
    static frame_queue_t q;
    q.head = 0xFFFFFFF0U; /* as after four billion frames */
    q.tail = 0xFFFFFFF0U;
    hal_can_frame_t out;
    for (uint32_t i = 0U; i < 40U; i++) {
        const hal_can_frame_t f = frame(i, (uint8_t)i);
        assert_true(frame_queue_push(&q, &f));
        assert_int_equal(frame_queue_count(&q), 1);
        assert_true(frame_queue_pop(&q, &out));
        assert_int_equal(out.id, i);
    }
    assert_int_equal(frame_queue_count(&q), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fifo_order_and_content),
        cmocka_unit_test(full_queue_refuses_and_keeps_the_oldest),
        cmocka_unit_test(indices_wrap_around_uint32),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
