/**
 * @file test_bxcan_driver.c
 * @brief The bxCAN driver (hal/stm32f4/hal_can.c) on the host, against RAM standing in for
 *        the peripheral (STM32F4_TEST_REGS). qemu has no bxCAN model, so this is where the
 *        driver's register use is checked: mode changes, bit timing, filters, interrupts,
 *        mailboxes, the receive path and the error counting.
 *
 * The "hardware" reacts in hal_time_us(), which every bounded wait calls: with the model
 * alive, MSR.INAK follows MCR.INRQ; a dead peripheral reads 0; a bus held dominant never lets
 * the controller leave initialization.
 */
#include "test_common.h"

#include "bxcan_timing.h"
#include "frame_queue.h"
#include "hal_can.h"
#include "hal_stm32f4.h"
#include "hal_timer.h"
#include "stm32f4_fake.h"

void CAN1_RX0_IRQHandler(void);
void CAN1_SCE_IRQHandler(void);

typedef enum { MODEL_ALIVE, MODEL_DEAD, MODEL_BUS_DOMINANT } model_t;

static model_t model;
static uint64_t now_us;
static const clock_tree_t tree = {168000000U, 42000000U, 84000000U, 84000000U, 1U};

uint64_t hal_time_us(void)
{
    if (model == MODEL_DEAD) {
        fake_hw.can.MSR = 0U; /* unclocked: reads as zero */
    } else if ((fake_hw.can.MCR & CAN_MCR_INRQ) != 0U) {
        fake_hw.can.MSR = (fake_hw.can.MSR | CAN_MSR_INAK) & ~CAN_MSR_SLAK;
    } else if (model == MODEL_ALIVE) {
        fake_hw.can.MSR &= ~CAN_MSR_INAK; /* 11 recessive bits seen: on the bus */
    }
    return now_us++;
}

const clock_tree_t *hal_stm32f4_clock(void)
{
    return &tree;
}

static const hal_can_filter_t plant_block[1] = {{0x100U, 0x780U}};

static int reset(void **state)
{
    (void)state;
    hal_can_close();
    memset(&fake_hw, 0, sizeof fake_hw);
    fake_hw.can.MSR = CAN_MSR_SLAK; /* after reset the bxCAN sleeps */
    model = MODEL_ALIVE;
    now_us = 0U;
    return 0;
}

static void open_sets_timing_filters_interrupts_and_pins(void **state)
{
    (void)state;
    assert_int_equal(hal_can_open("can1", plant_block, 1U), HAL_OK);
    bxcan_timing_t bt;
    assert_int_equal(bxcan_timing(42000000U, 500000U, &bt), HAL_OK);
    assert_int_equal(fake_hw.can.BTR, bxcan_btr(&bt));
    assert_int_equal(fake_hw.can.MCR & (CAN_MCR_INRQ | CAN_MCR_SLEEP), 0);   /* on the bus */
    assert_int_equal(fake_hw.can.MCR & (CAN_MCR_ABOM | CAN_MCR_TXFP), CAN_MCR_ABOM | CAN_MCR_TXFP);
    assert_int_equal(fake_hw.can.FMR & CAN_FMR_FINIT, 0);
    assert_int_equal(fake_hw.can.FA1R, 1U);       /* one bank active */
    assert_int_equal(fake_hw.can.FM1R & 1U, 0U);  /* mask mode */
    assert_int_equal(fake_hw.can.FS1R & 1U, 1U);  /* 32-bit */
    assert_int_equal(fake_hw.can.FFA1R & 1U, 0U); /* FIFO 0 */
    assert_int_equal(fake_hw.can.FB[0].FR1, 0x100U << 21);
    assert_int_equal(fake_hw.can.FB[0].FR2, (0x780U << 21) | CAN_RIR_IDE | CAN_RIR_RTR);
    const uint32_t want_ier = CAN_IER_FMPIE0 | CAN_IER_FOVIE0 | CAN_IER_BOFIE | CAN_IER_LECIE |
                              CAN_IER_ERRIE;
    assert_int_equal(fake_hw.can.IER & want_ier, want_ier);
    const uint8_t *ipr = (const uint8_t *)&fake_hw.scs[0x400 / 4];
    assert_int_equal(ipr[20], 1U << 4); /* RX0 and status change at priority 1 */
    assert_int_equal(ipr[22], 1U << 4);
    assert_true((fake_hw.scs[0x100 / 4] & (1U << 22)) != 0U); /* ISER is write-1-to-set: the last */
    assert_int_equal(fake_hw.rcc.APB1ENR & RCC_APB1ENR_CAN1, RCC_APB1ENR_CAN1);
    assert_int_equal((fake_hw.gpiob.MODER >> 16) & 0xFU, 0xAU); /* PB8, PB9 alternate function */
    assert_int_equal(fake_hw.gpiob.AFR[1] & 0xFFU, 0x99U);      /* AF9 */
}

static void a_missing_peripheral_times_out_in_10_ms_and_says_why(void **state)
{
    (void)state;
    model = MODEL_DEAD;
    assert_int_equal(hal_can_open("can1", plant_block, 1U), HAL_ERR_TIMEOUT);
    assert_non_null(strstr(hal_last_error(), "CAN_MSR.INAK"));
    assert_in_range(now_us, 10000U, 10010U); /* bounded by the time base, not the poll count */
    const hal_can_frame_t f = {0x180U, 8U, {0}};
    assert_int_equal(hal_can_send(&f), HAL_ERR_IO);
    hal_can_frame_t in;
    assert_true(hal_can_receive(&in) < 0);
    hal_can_stats_t s;
    hal_can_stats(&s);
    assert_int_equal(s.tx_dropped, 1);
}

static void a_bus_held_dominant_times_out_leaving_initialization(void **state)
{
    (void)state;
    model = MODEL_BUS_DOMINANT;
    assert_int_equal(hal_can_open("can1", plant_block, 1U), HAL_ERR_TIMEOUT);
    assert_non_null(strstr(hal_last_error(), "did not leave initialization mode"));
    assert_int_equal(fake_hw.can.IER, 0U); /* no interrupts left enabled */
    assert_int_equal(fake_hw.can.MCR, CAN_MCR_INRQ); /* and it does not join the bus later */
}

static void bad_arguments_are_refused(void **state)
{
    (void)state;
    hal_can_filter_t many[15];
    memset(many, 0, sizeof many);
    assert_int_equal(hal_can_open("can1", many, 15U), HAL_ERR_ARG);
    assert_int_equal(hal_can_open("can1", many, 0U), HAL_ERR_ARG);
    assert_int_equal(hal_can_open("can1", NULL, 1U), HAL_ERR_ARG);
}

static void send_fills_a_free_mailbox_and_counts_a_full_set(void **state)
{
    (void)state;
    assert_int_equal(hal_can_open("can1", plant_block, 1U), HAL_OK);
    hal_can_stats_t before;
    hal_can_stats(&before); /* the counters only ever increase, across opens too */
    const hal_can_frame_t f = {0x180U, 8U, {1, 2, 3, 4, 5, 6, 7, 8}};
    fake_hw.can.TSR = CAN_TSR_TME0 | (CAN_TSR_TME0 << 1) | (CAN_TSR_TME0 << 2);
    assert_int_equal(hal_can_send(&f), HAL_OK);
    assert_int_equal(fake_hw.can.TX[0].IR, (0x180U << 21) | CAN_TIR_TXRQ);
    assert_int_equal(fake_hw.can.TX[0].DTR & 0xFU, 8U);
    assert_int_equal(fake_hw.can.TX[0].DLR, 0x04030201U);
    assert_int_equal(fake_hw.can.TX[0].DHR, 0x08070605U);
    fake_hw.can.TSR = CAN_TSR_TME0 << 2; /* only mailbox 2 is empty */
    assert_int_equal(hal_can_send(&f), HAL_OK);
    assert_int_equal(fake_hw.can.TX[2].IR, (0x180U << 21) | CAN_TIR_TXRQ);
    fake_hw.can.TSR = 0U; /* all three pending */
    assert_int_equal(hal_can_send(&f), HAL_ERR_TX_FULL);
    const hal_can_frame_t bad = {0x800U, 8U, {0}};
    fake_hw.can.TSR = CAN_TSR_TME0;
    assert_int_equal(hal_can_send(&bad), HAL_ERR_ARG);
    hal_can_stats_t s;
    hal_can_stats(&s);
    assert_int_equal(s.tx_frames - before.tx_frames, 2);
    assert_int_equal(s.tx_dropped - before.tx_dropped, 2);
}

/* A frame in FIFO 0 as the hardware presents it. */
static void arrive(uint32_t ir, uint32_t dlc, uint32_t lo, uint32_t hi)
{
    fake_hw.can.RX[0].IR = ir;
    fake_hw.can.RX[0].DTR = dlc;
    fake_hw.can.RX[0].DLR = lo;
    fake_hw.can.RX[0].DHR = hi;
    fake_hw.can.RF0R = 1U; /* FMP0 = 1; the driver's RFOM0 write clears it here */
    CAN1_RX0_IRQHandler();
}

static void the_receive_interrupt_queues_frames_and_counts_losses(void **state)
{
    (void)state;
    assert_int_equal(hal_can_open("can1", plant_block, 1U), HAL_OK);
    hal_can_frame_t f;
    assert_int_equal(hal_can_receive(&f), 0);
    arrive(0x101U << 21, 8U, 0x44332211U, 0x88776655U);
    assert_int_equal(fake_hw.can.RF0R & CAN_RF0R_RFOM0, CAN_RF0R_RFOM0); /* slot released */
    assert_int_equal(hal_can_receive(&f), 1);
    assert_int_equal(f.id, 0x101U);
    assert_int_equal(f.len, 8U);
    assert_int_equal(f.data[0], 0x11U);
    assert_int_equal(f.data[7], 0x88U);
    assert_int_equal(hal_can_receive(&f), 0);
    arrive((0x101U << 21) | CAN_RIR_IDE, 8U, 0U, 0U); /* extended: the filters should not pass it */
    assert_int_equal(hal_can_receive(&f), 0);
    for (unsigned i = 0U; i < FRAME_QUEUE_LEN + 3U; i++) {
        arrive(0x102U << 21, 8U, i, 0U);
    }
    hal_can_stats_t s;
    hal_can_stats(&s);
    assert_int_equal(s.rx_errors, 1);   /* first test to count these */
    assert_int_equal(s.rx_overruns, 3);
    unsigned n = 0U;
    while (hal_can_receive(&f) == 1) {
        assert_int_equal(f.data[0], n); /* the oldest were kept */
        n++;
    }
    assert_int_equal(n, FRAME_QUEUE_LEN);
}

static void the_status_interrupt_counts_errors_and_bus_off_entries(void **state)
{
    (void)state;
    assert_int_equal(hal_can_open("can1", plant_block, 1U), HAL_OK);
    hal_can_stats_t before;
    hal_can_stats(&before);
    fake_hw.can.ESR = CAN_ESR_BOFF | (3U << CAN_ESR_LEC_SHIFT); /* form error, then bus-off */
    CAN1_SCE_IRQHandler();
    assert_int_equal(fake_hw.can.ESR, 7U << CAN_ESR_LEC_SHIFT); /* LEC parked at "set by software" */
    fake_hw.can.ESR = CAN_ESR_BOFF | (7U << CAN_ESR_LEC_SHIFT);   /* still off, no new error */
    CAN1_SCE_IRQHandler();
    fake_hw.can.ESR = 0U; /* ABOM brought it back */
    CAN1_SCE_IRQHandler();
    fake_hw.can.ESR = CAN_ESR_BOFF;
    CAN1_SCE_IRQHandler();
    hal_can_stats_t s;
    fake_hw.can.ESR = (5U << 16) | (9U << 24);
    hal_can_stats(&s);
    assert_int_equal(s.error_frames - before.error_frames, 1);
    assert_int_equal(s.bus_off - before.bus_off, 2);
    assert_int_equal(s.tx_error_counter, 5);
    assert_int_equal(s.rx_error_counter, 9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(open_sets_timing_filters_interrupts_and_pins, reset),
        cmocka_unit_test_setup(a_missing_peripheral_times_out_in_10_ms_and_says_why, reset),
        cmocka_unit_test_setup(a_bus_held_dominant_times_out_leaving_initialization, reset),
        cmocka_unit_test_setup(bad_arguments_are_refused, reset),
        cmocka_unit_test_setup(send_fills_a_free_mailbox_and_counts_a_full_set, reset),
        cmocka_unit_test_setup(the_receive_interrupt_queues_frames_and_counts_losses, reset),
        cmocka_unit_test_setup(the_status_interrupt_counts_errors_and_bus_off_entries, reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
