/**
 * @file console.h
 * @brief Debug console on USART1 (PA9, 115200 8N1): boot messages, faults and a status line
 *        per second. Text only, no printf (it would not fit the flash budget). Main loop
 *        only, never from an interrupt. A character that cannot be sent within the time of
 *        two characters is dropped with the rest of its line and counted.
 */
#ifndef CONSOLE_H
#define CONSOLE_H

#include <stdint.h>

/** Set up the pin and the USART for pclk2_hz. */
void console_init(uint32_t pclk2_hz);

/** Write a string. */
void console_puts(const char *s);

/** Write an unsigned decimal. */
void console_u32(uint32_t v);

/** Write a signed value with 4 decimals ("-1.2345", "nan", "inf"). */
void console_f4(float v);

/** Characters dropped so far. */
uint32_t console_dropped(void);

#endif /* CONSOLE_H */
