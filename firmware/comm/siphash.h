/**
 * @file siphash.h
 * @brief SipHash-2-4 (Aumasson and Bernstein, 2012): a keyed 64-bit pseudo-random function
 *        of a byte string, used by the XCP slave to derive seeds and check keys.
 *
 * The key is 16 bytes (k0 and k1, each little-endian); the result is the 64-bit value the
 * reference implementation returns (its output bytes are that value, little-endian).
 * Pure function: no state, reentrant, ISR-safe; the work is linear in len (2 rounds per
 * 8-byte word, 4 to finish).
 */
#ifndef SIPHASH_H
#define SIPHASH_H

#include <stddef.h>
#include <stdint.h>

/** Bytes of a SipHash key. */
#define SIPHASH_KEY_LEN 16U

/** SipHash-2-4 of msg[0..len) under key; msg may be NULL when len is 0. */
uint64_t siphash24(const uint8_t key[SIPHASH_KEY_LEN], const uint8_t *msg, size_t len);

#endif /* SIPHASH_H */
