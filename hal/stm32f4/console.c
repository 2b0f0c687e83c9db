/** @file console.c @brief Debug console on USART1 (see console.h). */
#include "console.h"

#include <math.h>
#include <stdbool.h>

#include "board.h"
#include "hal_stm32f4.h"

/* Two characters at 115200 bit/s are 174 us; 20,000 polls take longer than that at 168 MHz. */
#define TXE_POLLS 20000U

static uint32_t dropped;
static bool line_lost;

void console_init(uint32_t pclk2_hz)
{
    RCC->AHB1ENR |= BOARD_CONSOLE_GPIO_EN;
    RCC->APB2ENR |= RCC_APB2ENR_USART1;
    gpio_alternate(BOARD_CONSOLE_GPIO, BOARD_CONSOLE_TX_PIN, BOARD_CONSOLE_AF);
    USART1->CR1 = 0U;
    USART1->BRR = (pclk2_hz + BOARD_CONSOLE_BAUD / 2U) / BOARD_CONSOLE_BAUD; /* oversampling 16 */
    USART1->CR1 = USART_CR1_UE | USART_CR1_TE;
    line_lost = false;
}

static void put_char(char c)
{
    if (line_lost) {
        dropped++;
    } else if (hal_poll_bits(&USART1->SR, USART_SR_TXE, USART_SR_TXE, TXE_POLLS) == HAL_OK) {
        USART1->DR = (uint32_t)(unsigned char)c;
    } else {
        line_lost = true;
        dropped++;
    }
    if (c == '\n') {
        line_lost = false;
    }
}

void console_puts(const char *s)
{
    while (*s != '\0') {
        put_char(*s);
        s++;
    }
}

void console_u32(uint32_t v)
{
    char buf[10];
    unsigned n = 0U;
    do {
        buf[n] = (char)('0' + (char)(v % 10U));
        n++;
        v /= 10U;
    } while (v != 0U);
    while (n > 0U) {
        n--;
        put_char(buf[n]);
    }
}

void console_f4(float v)
{
    if (isnan(v)) {
        console_puts("nan");
        return;
    }
    if (v < 0.0f) {
        put_char('-');
        v = -v;
    }
    if (v >= 4.0e9f) {
        console_puts("inf");
        return;
    }
    uint32_t whole = (uint32_t)v;
    uint32_t frac = (uint32_t)((v - (float)whole) * 10000.0f + 0.5f);
    if (frac >= 10000U) {
        whole++;
        frac -= 10000U;
    }
    console_u32(whole);
    put_char('.');
    for (uint32_t d = 1000U; d > 0U; d /= 10U) {
        put_char((char)('0' + (char)((frac / d) % 10U)));
    }
}

uint32_t console_dropped(void)
{
    return dropped;
}
