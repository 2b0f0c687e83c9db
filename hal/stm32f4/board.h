/**
 * @file board.h
 * @brief What the board provides: crystal, pins, console. Change these for another
 *        STM32F405/407 board; nothing else in the backend names a pin or a frequency.
 */
#ifndef BOARD_H
#define BOARD_H

/** External crystal (HSE), Hz. 8 MHz on the STM32F4-Discovery and most Nucleo-style boards. */
#define BOARD_HSE_HZ 8000000U

/** CAN1 on PB8 (RX) / PB9 (TX), alternate function 9. */
#define BOARD_CAN_GPIO GPIOB
#define BOARD_CAN_GPIO_EN RCC_AHB1ENR_GPIOB
#define BOARD_CAN_RX_PIN 8U
#define BOARD_CAN_TX_PIN 9U
#define BOARD_CAN_AF 9U

/** CAN bit rate, bit/s: 500000 or 1000000 (bxcan_timing.h computes the timing). */
#define BOARD_CAN_BITRATE 500000U

/** Debug console: USART1 TX on PA9, alternate function 7, 8N1. */
#define BOARD_CONSOLE_GPIO GPIOA
#define BOARD_CONSOLE_GPIO_EN RCC_AHB1ENR_GPIOA
#define BOARD_CONSOLE_TX_PIN 9U
#define BOARD_CONSOLE_AF 7U
#define BOARD_CONSOLE_BAUD 115200U

/** Independent watchdog time-out, ms: several control periods, well under a plant's patience. */
#define BOARD_WATCHDOG_MS 100U

#endif /* BOARD_H */
