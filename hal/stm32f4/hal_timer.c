/**
 * @file hal_timer.c
 * @brief STM32F4 HAL timer: TIM5 free-running at 1 MHz is the time base (32 bits, extended
 *        to 64 in software); the Cortex-M4 SysTick, clocked by HCLK, interrupts every period
 *        and runs the registered tick in that interrupt, measuring how late each entry is and
 *        counting the periods a tick overran.
 *
 * Why the SysTick and not TIM2 for the tick: both are hardware timers, but qemu's TIM2 model
 * does not restart its counter at the update event, so after the first period it raises the
 * interrupt back to back; the SysTick is modelled exactly, and the processor-in-the-loop
 * runs must behave as the board does. The SysTick's 24 bits give periods up to 99 ms at
 * 168 MHz (1 s on the 16 MHz HSI).
 */
#include "hal_timer.h"

#include "hal_stm32f4.h"
#include "lateness.h"

#define LATE_BINS 128U   /* 1 us bins up to 127 us: interrupt latency, not scheduling */
#define TICK_PRIORITY 2U /* below the CAN interrupts (1) */

static const clock_tree_t *clk;
static uint32_t time_hi;
static uint32_t time_last;
static uint32_t cycles_per_us;
static volatile uint32_t periods;
static volatile uint32_t overruns;
static uint32_t bins[LATE_BINS];
static lateness_hist_t hist;
static hal_tick_fn_t tick_fn;
static void *tick_ctx;

void SysTick_Handler(void);

void hal_stm32f4_init(const clock_tree_t *t)
{
    clk = t;
    RCC->APB1ENR |= RCC_APB1ENR_TIM5;
    TIM5->CR1 = 0U;
    TIM5->PSC = (t->tim_apb1_hz / 1000000U) - 1U; /* 1 MHz on every clock tree */
    TIM5->ARR = 0xFFFFFFFFU;
    TIM5->EGR = TIM_EGR_UG; /* load the prescaler now */
    TIM5->SR = 0U;
    time_hi = 0U;
    time_last = 0U;
    TIM5->CR1 = TIM_CR1_CEN;
}

const clock_tree_t *hal_stm32f4_clock(void)
{
    return clk;
}

uint64_t hal_time_us(void)
{
    const uint32_t primask = irq_save();
    const uint32_t now = TIM5->CNT;
    if (now < time_last) {
        time_hi++; /* needs a call at least every 71 minutes: the tick makes one */
    }
    time_last = now;
    const uint64_t t = ((uint64_t)time_hi << 32U) | now;
    irq_restore(primask);
    return t;
}

void hal_timer_on_tick(hal_tick_fn_t fn, void *ctx)
{
    tick_fn = fn;
    tick_ctx = ctx;
}

hal_status_t hal_timer_start(uint32_t period_us)
{
    cycles_per_us = clk->sysclk_hz / 1000000U;
    const uint64_t reload = (uint64_t)period_us * cycles_per_us;
    if ((period_us == 0U) || (reload - 1U > SYSTICK_LOAD_MAX)) {
        hal_set_error("timer: the period does not fit the SysTick (24 bits of HCLK)");
        return HAL_ERR_ARG;
    }
    SYSTICK->CTRL = 0U;
    periods = 0U;
    overruns = 0U;
    lateness_init(&hist, bins, LATE_BINS);
    SYSTICK->LOAD = (uint32_t)reload - 1U;
    SYSTICK->VAL = 0U;
    SCB_SHPR3 = (SCB_SHPR3 & 0x00FFFFFFU) | ((uint32_t)(TICK_PRIORITY << 4U) << 24U);
    SYSTICK->CTRL = SYSTICK_CTRL_CLKSOURCE | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_ENABLE;
    if ((SYSTICK->CTRL & SYSTICK_CTRL_ENABLE) == 0U) {
        hal_set_error("timer: the SysTick did not start (CTRL.ENABLE reads 0)");
        return HAL_ERR_IO;
    }
    return HAL_OK;
}

void SysTick_Handler(void)
{
    /* The counter runs down from LOAD after the deadline: LOAD - VAL cycles late. Reading
     * CTRL clears COUNTFLAG, so a set flag after the tick means the next period began. */
    const uint32_t late_cycles = SYSTICK->LOAD - SYSTICK->VAL;
    (void)SYSTICK->CTRL;
    (void)hal_time_us(); /* keeps the 64-bit extension of the time base current */
    lateness_add(&hist, (int64_t)(late_cycles / cycles_per_us));
    periods++;
    if (tick_fn != NULL) {
        tick_fn(tick_ctx);
    }
    if ((SYSTICK->CTRL & SYSTICK_CTRL_COUNTFLAG) != 0U) {
        overruns++; /* that period's deadline passed inside the tick: it is not run late */
        SCB_ICSR = SCB_ICSR_PENDSTCLR;
    }
}

hal_status_t hal_timer_wait(void)
{
    const uint32_t seen = periods;
    while (periods == seen) {
        if ((SYSTICK->CTRL & SYSTICK_CTRL_ENABLE) == 0U) {
            hal_set_error("timer: the SysTick has stopped");
            return HAL_ERR_TIMEOUT;
        }
        __asm__ volatile("wfi"); /* a dead timer never wakes us: the watchdog then resets */
    }
    return HAL_OK;
}

void hal_timer_stats(hal_timer_stats_t *s)
{
    s->periods = periods;
    s->overruns = overruns;
    s->late_max_us = hist.max_us;
    s->late_p50_us = lateness_percentile(&hist, 500U);
    s->late_p99_us = lateness_percentile(&hist, 990U);
    s->spun = 0U; /* no busy-wait on the MCU: the tick is the SysTick interrupt's */
}

hal_status_t hal_realtime_setup(int priority)
{
    (void)priority; /* the tick already runs in an interrupt */
    return HAL_OK;
}
