/**
 * @file stm32f4_fake.h
 * @brief RAM standing in for the STM32F4 register blocks in host tests of the MCU backend
 *        (built with STM32F4_TEST_REGS, see hal/stm32f4/stm32f4.h). Plain memory: a test
 *        plays the hardware's part itself, in the hooks the driver calls (hal_time_us()).
 */
#ifndef STM32F4_FAKE_H
#define STM32F4_FAKE_H

#include <stdint.h>

#include "stm32f4.h"

typedef struct {
    rcc_regs_t rcc;
    uint32_t flash_acr;
    uint32_t pwr_cr;
    gpio_regs_t gpioa;
    gpio_regs_t gpiob;
    can_regs_t can;
    iwdg_regs_t iwdg;
    tim_regs_t tim5;
    rng_regs_t rng;
    uint32_t dbgmcu_apb1_fz;
    uint32_t scs[0x1000 / 4]; /* 0xE000E000..0xE000EFFF: SysTick, NVIC, SCB */
} stm32f4_fake_t;

/** The stand-in registers; the test clears them between cases. */
extern stm32f4_fake_t fake_hw;

#endif /* STM32F4_FAKE_H */
