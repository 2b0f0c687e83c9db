/** @file gpio.c @brief GPIO pin set-up shared by the STM32F4 drivers (see hal_stm32f4.h). */
#include "hal_stm32f4.h"

void gpio_alternate(gpio_regs_t *g, uint32_t pin, uint32_t af)
{
    g->MODER = (g->MODER & ~(3U << (2U * pin))) | (2U << (2U * pin));
    g->OSPEEDR |= 3U << (2U * pin);
    g->AFR[pin >> 3U] = (g->AFR[pin >> 3U] & ~(0xFU << (4U * (pin & 7U)))) |
                        (af << (4U * (pin & 7U)));
}
