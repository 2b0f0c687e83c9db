/**
 * @file test_stm32f4_setup.c
 * @brief Clock tree and watchdog set-up (hal/stm32f4/clock.c, iwdg.c) on the host against
 *        stand-in registers. qemu models neither the RCC nor the IWDG.
 *
 * The stand-in RCC is plain memory: ready flags that the test sets beforehand stay set
 * (the driver only ORs into RCC_CR), which reaches every step up to the clock switch;
 * SWS is never confirmed, because the driver's own CFGR writes clear it here.
 */
#include "test_common.h"

#include "clock.h"
#include "hal_stm32f4.h"
#include "hal_timer.h"
#include "iwdg.h"
#include "stm32f4_fake.h"

static uint64_t now_us;

uint64_t hal_time_us(void)
{
    return now_us++;
}

static int reset(void **state)
{
    (void)state;
    memset(&fake_hw, 0, sizeof fake_hw);
    now_us = 0U;
    return 0;
}

static void assert_hsi_fallback(const clock_tree_t *t)
{
    assert_int_equal(t->from_hse, 0);
    assert_int_equal(t->sysclk_hz, 16000000U);
    assert_int_equal(t->pclk1_hz, 16000000U);
    assert_int_equal(t->pclk2_hz, 16000000U);
    assert_int_equal(t->tim_apb1_hz, 16000000U);
}

static void no_crystal_falls_back_to_the_hsi_and_says_so(void **state)
{
    (void)state;
    clock_tree_t t;
    assert_int_equal(clock_init(&t), HAL_ERR_TIMEOUT);
    assert_hsi_fallback(&t);
    assert_non_null(strstr(hal_last_error(), "HSERDY"));
    assert_int_equal(fake_hw.rcc.CR & RCC_CR_HSEON, 0); /* the oscillator is switched off again */
    assert_int_equal(fake_hw.rcc.PLLCFGR, 0);           /* nothing past the failed step */
}

static void the_pll_is_programmed_for_168_mhz_from_8_mhz(void **state)
{
    (void)state;
    fake_hw.rcc.CR = RCC_CR_HSERDY; /* the crystal runs; the PLL never locks */
    clock_tree_t t;
    assert_int_equal(clock_init(&t), HAL_ERR_TIMEOUT);
    /* M = 8 (1 MHz in), N = 336 (VCO 336 MHz), P = 2 (168 MHz), Q = 7 (48 MHz), source HSE:
     * the value RM0090's clock tree gives for an 8 MHz crystal */
    assert_int_equal(fake_hw.rcc.PLLCFGR, 0x07405408U);
    assert_non_null(strstr(hal_last_error(), "PLLRDY"));
    assert_int_equal(fake_hw.rcc.CR & (RCC_CR_PLLON | RCC_CR_HSEON), 0);
    assert_int_equal(fake_hw.pwr_cr & PWR_CR_VOS, PWR_CR_VOS); /* scale 1 before 168 MHz */
    assert_hsi_fallback(&t);
}

static void an_unconfirmed_switch_leaves_every_bus_on_the_hsi(void **state)
{
    (void)state;
    fake_hw.rcc.CR = RCC_CR_HSERDY | RCC_CR_PLLRDY;
    clock_tree_t t;
    assert_int_equal(clock_init(&t), HAL_ERR_TIMEOUT);
    assert_non_null(strstr(hal_last_error(), "SWS"));
    /* five wait states were set before the switch was asked for; back on the HSI the bus
     * prescalers are undivided again, so the 16 MHz the tree reports is true */
    assert_int_equal(fake_hw.flash_acr & 0xFU, 5U);
    assert_int_equal(fake_hw.rcc.CFGR, 0U);
    assert_hsi_fallback(&t);
}

static void watchdog_prescaler_reload_and_debug_freeze(void **state)
{
    (void)state;
    assert_int_equal(iwdg_start(100U), HAL_OK); /* SR reads 0: updates done */
    assert_int_equal(fake_hw.iwdg.PR, 3U);       /* LSI / 32: 1 ms per count */
    assert_int_equal(fake_hw.iwdg.RLR, 100U);
    assert_int_equal(fake_hw.iwdg.KR, IWDG_KEY_FEED); /* the last key written: fed */
    assert_true((fake_hw.dbgmcu_apb1_fz & DBGMCU_APB1_FZ_IWDG_STOP) != 0U);
    assert_int_equal(iwdg_start(0U), HAL_ERR_ARG);
    assert_int_equal(iwdg_start(4096U), HAL_ERR_ARG);
}

static void watchdog_update_that_never_completes_times_out(void **state)
{
    (void)state;
    fake_hw.iwdg.SR = IWDG_SR_PVU;
    assert_int_equal(iwdg_start(50U), HAL_ERR_TIMEOUT);
    assert_in_range(now_us, 10000U, 10010U);
    assert_non_null(strstr(hal_last_error(), "IWDG_SR"));
}

static void reset_cause_is_read_once(void **state)
{
    (void)state;
    fake_hw.rcc.CSR = RCC_CSR_IWDGRSTF;
    assert_true(iwdg_caused_last_reset());
    assert_true((fake_hw.rcc.CSR & RCC_CSR_RMVF) != 0U); /* flags cleared for the next boot */
    fake_hw.rcc.CSR = RCC_CSR_PINRSTF;
    assert_false(iwdg_caused_last_reset());
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(no_crystal_falls_back_to_the_hsi_and_says_so, reset),
        cmocka_unit_test_setup(the_pll_is_programmed_for_168_mhz_from_8_mhz, reset),
        cmocka_unit_test_setup(an_unconfirmed_switch_leaves_every_bus_on_the_hsi, reset),
        cmocka_unit_test_setup(watchdog_prescaler_reload_and_debug_freeze, reset),
        cmocka_unit_test_setup(watchdog_update_that_never_completes_times_out, reset),
        cmocka_unit_test_setup(reset_cause_is_read_once, reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
