/**
 * @file hal_can.c
 * @brief STM32F4 HAL CAN: a register-level bxCAN (CAN1) driver.
 *
 * - Bit timing from the APB1 clock for BOARD_CAN_BITRATE (bxcan_timing.h).
 * - One 32-bit mask filter bank per acceptance filter, standard data frames only (IDE and
 *   RTR are part of every mask), all into FIFO 0.
 * - The FIFO 0 interrupt moves frames into a queue (frame_queue.h) that hal_can_receive()
 *   empties; a full queue or a hardware FIFO overrun counts the lost frame.
 * - Three transmit mailboxes in request order (TXFP); no free mailbox = HAL_ERR_TX_FULL.
 * - The status-change interrupt counts bus errors (LEC) and bus-off entries; the hardware
 *   recovers from bus-off by itself (ABOM: after 128 x 11 recessive bits).
 * - Every wait on the peripheral is bounded (10 ms) and returns HAL_ERR_TIMEOUT with a
 *   hal_last_error() text that names the missing acknowledgement.
 * Context: hal_can_open()/hal_can_close() from the main loop; hal_can_send() and
 * hal_can_receive() from one context (the control tick); the interrupts run at priority 1.
 */
#include "hal_can.h"

#include <stdbool.h>

#include "board.h"
#include "bxcan_timing.h"
#include "frame_queue.h"
#include "hal_stm32f4.h"
#include "hal_timer.h"

#define CAN_WAIT_US 10000U
#define CAN_IRQ_PRIORITY 1U
#define CAN_FILTER_BANKS 14U /* CAN1's share with the reset value of CAN_FMR.CAN2SB */

static frame_queue_t rxq;
static hal_can_stats_t stats;
static volatile bool is_open;
static bool was_bus_off;

void CAN1_RX0_IRQHandler(void);
void CAN1_SCE_IRQHandler(void);

/* The identifier register layout of a standard data frame (RM0090 figure 341). */
static uint32_t std_id_bits(uint32_t id)
{
    return (id & 0x7FFU) << CAN_ID_STD_SHIFT;
}

static void set_filters(const hal_can_filter_t filters[], unsigned n)
{
    CAN1->FMR |= CAN_FMR_FINIT;
    CAN1->FA1R = 0U;
    CAN1->FM1R = 0U;                           /* mask mode */
    CAN1->FS1R = (1U << CAN_FILTER_BANKS) - 1U; /* 32-bit scale */
    CAN1->FFA1R = 0U;                          /* FIFO 0 */
    for (unsigned i = 0U; i < n; i++) {
        CAN1->FB[i].FR1 = std_id_bits(filters[i].id);
        CAN1->FB[i].FR2 = std_id_bits(filters[i].mask) | CAN_RIR_IDE | CAN_RIR_RTR;
    }
    CAN1->FA1R = (1U << n) - 1U;
    CAN1->FMR &= ~CAN_FMR_FINIT;
}

static void stop_interrupts(void)
{
    nvic_disable(IRQ_CAN1_RX0);
    nvic_disable(IRQ_CAN1_SCE);
    CAN1->IER = 0U;
}

hal_status_t hal_can_open(const char *channel, const hal_can_filter_t filters[],
                          unsigned n_filters)
{
    bxcan_timing_t bt;
    (void)channel; /* one channel: CAN1 */
    hal_can_close();
    if ((filters == NULL) || (n_filters == 0U) || (n_filters > CAN_FILTER_BANKS)) {
        hal_set_error("bxCAN: 1..14 acceptance filters");
        return HAL_ERR_ARG;
    }
    if (bxcan_timing(hal_stm32f4_clock()->pclk1_hz, BOARD_CAN_BITRATE, &bt) != HAL_OK) {
        hal_set_error("bxCAN: no exact bit timing for BOARD_CAN_BITRATE from this APB1 clock");
        return HAL_ERR_ARG;
    }
    RCC->AHB1ENR |= BOARD_CAN_GPIO_EN;
    RCC->APB1ENR |= RCC_APB1ENR_CAN1;
    gpio_alternate(BOARD_CAN_GPIO, BOARD_CAN_RX_PIN, BOARD_CAN_AF);
    gpio_alternate(BOARD_CAN_GPIO, BOARD_CAN_TX_PIN, BOARD_CAN_AF);

    CAN1->MCR = CAN_MCR_INRQ; /* leave sleep, request initialization */
    if (hal_wait_bits_us(&CAN1->MSR, CAN_MSR_INAK | CAN_MSR_SLAK, CAN_MSR_INAK, CAN_WAIT_US) !=
        HAL_OK) {
        hal_set_error("bxCAN: the initialization request was not acknowledged (CAN_MSR.INAK) "
                      "within 10 ms: the peripheral is missing or not clocked");
        return HAL_ERR_TIMEOUT;
    }
    CAN1->MCR = CAN_MCR_INRQ | CAN_MCR_ABOM | CAN_MCR_TXFP;
    CAN1->BTR = bxcan_btr(&bt);
    set_filters(filters, n_filters);
    frame_queue_reset(&rxq);
    was_bus_off = false;
    CAN1->IER = CAN_IER_FMPIE0 | CAN_IER_FOVIE0 | CAN_IER_EWGIE | CAN_IER_EPVIE |
                CAN_IER_BOFIE | CAN_IER_LECIE | CAN_IER_ERRIE;
    CAN1->MCR = CAN_MCR_ABOM | CAN_MCR_TXFP; /* normal mode: joins after 11 recessive bits */
    if (hal_wait_bits_us(&CAN1->MSR, CAN_MSR_INAK, 0U, CAN_WAIT_US) != HAL_OK) {
        stop_interrupts();
        CAN1->MCR = CAN_MCR_INRQ; /* stay off the bus: no acknowledging frames nobody reads */
        hal_set_error("bxCAN: did not leave initialization mode (CAN_MSR.INAK still set after "
                      "10 ms): the bus is not recessive (no transceiver, CAN_RX not connected, "
                      "or the bus is held dominant)");
        return HAL_ERR_TIMEOUT;
    }
    nvic_enable(IRQ_CAN1_RX0, CAN_IRQ_PRIORITY);
    nvic_enable(IRQ_CAN1_SCE, CAN_IRQ_PRIORITY);
    is_open = true;
    return HAL_OK;
}

void CAN1_RX0_IRQHandler(void)
{
    for (unsigned k = 0U; (k < 3U) && ((CAN1->RF0R & CAN_RF0R_FMP0) != 0U); k++) {
        hal_can_frame_t f;
        const uint32_t ir = CAN1->RX[0].IR;
        const uint32_t dlr = CAN1->RX[0].DLR;
        const uint32_t dhr = CAN1->RX[0].DHR;
        const uint32_t dlc = CAN1->RX[0].DTR & 0xFU;
        CAN1->RF0R = CAN_RF0R_RFOM0; /* release the FIFO slot */
        if ((ir & (CAN_RIR_IDE | CAN_RIR_RTR)) != 0U) {
            stats.rx_errors++; /* the filters admit none: a filter set-up fault */
            continue;
        }
        f.id = ir >> CAN_ID_STD_SHIFT;
        f.len = (uint8_t)((dlc > 8U) ? 8U : dlc);
        for (unsigned i = 0U; i < 4U; i++) {
            f.data[i] = (uint8_t)(dlr >> (8U * i));
            f.data[4U + i] = (uint8_t)(dhr >> (8U * i));
        }
        if (!frame_queue_push(&rxq, &f)) {
            stats.rx_overruns++;
        }
    }
    if ((CAN1->RF0R & CAN_RF0R_FOVR0) != 0U) {
        CAN1->RF0R = CAN_RF0R_FOVR0;
        stats.rx_overruns++; /* the hardware FIFO dropped a frame */
    }
}

void CAN1_SCE_IRQHandler(void)
{
    const uint32_t esr = CAN1->ESR;
    const uint32_t lec = (esr & CAN_ESR_LEC_MASK) >> CAN_ESR_LEC_SHIFT;
    const bool bus_off = (esr & CAN_ESR_BOFF) != 0U;
    if ((lec != 0U) && (lec != 7U)) {
        stats.error_frames++;
        CAN1->ESR = 7U << CAN_ESR_LEC_SHIFT; /* "set by software": the next error shows */
    }
    if (bus_off && !was_bus_off) {
        stats.bus_off++;
    }
    was_bus_off = bus_off;
    CAN1->MSR = CAN_MSR_ERRI;
}

int hal_can_receive(hal_can_frame_t *f)
{
    if (!is_open) {
        return (int)HAL_ERR_IO;
    }
    if (!frame_queue_pop(&rxq, f)) {
        return 0;
    }
    stats.rx_frames++;
    return 1;
}

hal_status_t hal_can_send(const hal_can_frame_t *f)
{
    if (!is_open) {
        stats.tx_dropped++;
        return HAL_ERR_IO;
    }
    if ((f->id > 0x7FFU) || (f->len > 8U)) {
        stats.tx_dropped++;
        return HAL_ERR_ARG;
    }
    const uint32_t tsr = CAN1->TSR;
    for (uint32_t box = 0U; box < 3U; box++) {
        if ((tsr & (CAN_TSR_TME0 << box)) == 0U) {
            continue;
        }
        CAN1->TSR = CAN_TSR_RQCP0 << (8U * box); /* acknowledge the previous result */
        can_mailbox_t *m = &CAN1->TX[box];
        uint32_t lo = 0U;
        uint32_t hi = 0U;
        for (unsigned i = 0U; i < 4U; i++) {
            lo |= (uint32_t)f->data[i] << (8U * i);
            hi |= (uint32_t)f->data[4U + i] << (8U * i);
        }
        m->DTR = f->len;
        m->DLR = lo;
        m->DHR = hi;
        m->IR = std_id_bits(f->id) | CAN_TIR_TXRQ;
        stats.tx_frames++;
        return HAL_OK;
    }
    stats.tx_dropped++;
    return HAL_ERR_TX_FULL;
}

hal_status_t hal_can_wait(uint32_t timeout_us)
{
    const uint64_t start = hal_time_us();
    while (frame_queue_count(&rxq) == 0U) {
        if ((hal_time_us() - start) >= timeout_us) {
            return HAL_ERR_TIMEOUT;
        }
    }
    return HAL_OK;
}

void hal_can_stats(hal_can_stats_t *s)
{
    *s = stats;
    if (is_open) {
        const uint32_t esr = CAN1->ESR;
        s->tx_error_counter = (uint8_t)(esr >> 16U);
        s->rx_error_counter = (uint8_t)(esr >> 24U);
    }
}

void hal_can_close(void)
{
    if (!is_open) {
        return;
    }
    is_open = false;
    stop_interrupts();
    CAN1->MCR = CAN_MCR_INRQ; /* off the bus */
}
