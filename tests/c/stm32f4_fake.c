/** @file stm32f4_fake.c @brief Address -> stand-in RAM for the STM32F4 backend's host tests. */
#include "stm32f4_fake.h"

#include <stdio.h>
#include <stdlib.h>

stm32f4_fake_t fake_hw;

void *stm32f4_test_map(uintptr_t address)
{
    const struct {
        uintptr_t base;
        size_t size;
        void *ram;
    } map[] = {
        {0x40023800U, sizeof fake_hw.rcc, &fake_hw.rcc},
        {0x40023C00U, sizeof fake_hw.flash_acr, &fake_hw.flash_acr},
        {0x40007000U, sizeof fake_hw.pwr_cr, &fake_hw.pwr_cr},
        {0x40020000U, sizeof fake_hw.gpioa, &fake_hw.gpioa},
        {0x40020400U, sizeof fake_hw.gpiob, &fake_hw.gpiob},
        {0x40006400U, sizeof fake_hw.can, &fake_hw.can},
        {0x40003000U, sizeof fake_hw.iwdg, &fake_hw.iwdg},
        {0x40000C00U, sizeof fake_hw.tim5, &fake_hw.tim5},
        {0x50060800U, sizeof fake_hw.rng, &fake_hw.rng},
        {0xE0042008U, sizeof fake_hw.dbgmcu_apb1_fz, &fake_hw.dbgmcu_apb1_fz},
        {0xE000E000U, sizeof fake_hw.scs, fake_hw.scs},
    };
    for (unsigned i = 0U; i < sizeof map / sizeof map[0]; i++) {
        if ((address >= map[i].base) && (address < map[i].base + map[i].size)) {
            return (uint8_t *)map[i].ram + (address - map[i].base);
        }
    }
    (void)fprintf(stderr, "stm32f4_fake: the code under test touched 0x%08lx, which is not "
                          "modelled; add the block to tests/c/stm32f4_fake.c\n",
                  (unsigned long)address);
    abort();
}
