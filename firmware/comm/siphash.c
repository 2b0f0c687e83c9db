/** @file siphash.c @brief SipHash-2-4, see siphash.h. */
#include "siphash.h"

static uint64_t rotl(uint64_t x, unsigned b)
{
    return (x << b) | (x >> (64U - b));
}

static uint64_t load_le(const uint8_t *p, size_t n)
{
    uint64_t v = 0U;
    for (size_t i = 0U; i < n; i++) {
        v |= (uint64_t)p[i] << (8U * i);
    }
    return v;
}

/* One SipRound on the state v[0..3]. */
static void sip_round(uint64_t v[4])
{
    v[0] += v[1];
    v[1] = rotl(v[1], 13U) ^ v[0];
    v[0] = rotl(v[0], 32U);
    v[2] += v[3];
    v[3] = rotl(v[3], 16U) ^ v[2];
    v[0] += v[3];
    v[3] = rotl(v[3], 21U) ^ v[0];
    v[2] += v[1];
    v[1] = rotl(v[1], 17U) ^ v[2];
    v[2] = rotl(v[2], 32U);
}

/* Absorb one 64-bit message word m with two rounds (the "2" of SipHash-2-4). */
static void compress(uint64_t v[4], uint64_t m)
{
    v[3] ^= m;
    sip_round(v);
    sip_round(v);
    v[0] ^= m;
}

uint64_t siphash24(const uint8_t key[SIPHASH_KEY_LEN], const uint8_t *msg, size_t len)
{
    const uint64_t k0 = load_le(key, 8U);
    const uint64_t k1 = load_le(&key[8], 8U);
    uint64_t v[4] = {k0 ^ 0x736f6d6570736575ULL, k1 ^ 0x646f72616e646f6dULL,
                     k0 ^ 0x6c7967656e657261ULL, k1 ^ 0x7465646279746573ULL};
    const size_t whole = len - (len % 8U);
    for (size_t i = 0U; i < whole; i += 8U) {
        compress(v, load_le(&msg[i], 8U));
    }
    /* the last word: the remaining bytes and the length's low byte on top */
    const uint64_t last = ((uint64_t)(len & 0xFFU) << 56U) |
                          ((len > whole) ? load_le(&msg[whole], len - whole) : 0U);
    compress(v, last);
    v[2] ^= 0xFFU;
    for (unsigned r = 0U; r < 4U; r++) { /* the "4" of SipHash-2-4 */
        sip_round(v);
    }
    return v[0] ^ v[1] ^ v[2] ^ v[3];
}
