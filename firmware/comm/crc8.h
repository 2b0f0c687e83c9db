/**
 * @file crc8.h
 * @brief CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xor-out 0xFF, no reflection), as in
 *        AUTOSAR E2E profile 1. Check value: crc8 of "123456789" is 0x4B.
 * Pure and reentrant; safe to call from an interrupt.
 */
#ifndef CRC8_H
#define CRC8_H

#include <stddef.h>
#include <stdint.h>

/** Continue a CRC over len bytes; start with CRC8_INIT, finish with crc8_final(). */
uint8_t crc8_update(uint8_t crc, const uint8_t *data, size_t len);

/** The final xor. */
uint8_t crc8_final(uint8_t crc);

/** Initial value. */
#define CRC8_INIT 0xFFU

/** One-shot CRC of len bytes. */
uint8_t crc8(const uint8_t *data, size_t len);

#endif /* CRC8_H */
