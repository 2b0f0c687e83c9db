/**
 * @file hal_random.c
 * @brief Random bytes on the STM32F405/407 (hal_random.h): the RNG peripheral, a true random
 *        source clocked from the PLL's 48 MHz output. Each 32-bit word is taken only when
 *        RNG_SR says it is ready and neither the clock nor the seed check failed, the first
 *        word after enabling is dropped, and a word equal to the one before it is refused
 *        (RM0090 24.3.1's continuous check).
 *
 * Fallback, when the RNG gives no good word within RNG_POLLS polls (no 48 MHz clock, a
 * faulty source, or qemu's STM32F405 machines, which model no RNG): SipHash-2-4 over a
 * start counter and a pool of RAM words kept in .noinit, with the TIM5 time base. The
 * counter goes up at every start and the pool is rewritten from the hash, so a reset never
 * repeats the bytes of the start before it; after a power cycle both begin from the SRAM's
 * power-up contents, which differ between chips and starts but are not guaranteed random.
 * hal_random_source() says "rng" or "fallback: no RNG (.noinit counter)".
 */
#include "hal_random.h"

#include <stdbool.h>

#include "hal_stm32f4.h"
#include "siphash.h"
#include "stm32f4.h"

#define RNG_POLLS 2000U /* a word takes 40 RNG clocks, under 1 us; about 0.3 ms at 168 MHz */
#define POOL_WORDS 4U

static const char *source = "none";

typedef struct {
    uint32_t starts;
    uint32_t pool[POOL_WORDS];
} noinit_pool_t;

__attribute__((section(".noinit"))) static noinit_pool_t pool;

/* One word from the RNG; false when none came good within RNG_POLLS. */
static bool rng_word(uint32_t *w)
{
    bool got = false;
    for (uint32_t i = 0U; (i < RNG_POLLS) && !got; i++) {
        const uint32_t sr = RNG->SR;
        if ((sr & (RNG_SR_CECS | RNG_SR_SECS)) != 0U) {
            break;
        }
        if ((sr & RNG_SR_DRDY) != 0U) {
            *w = RNG->DR;
            got = true;
        }
    }
    return got;
}

static bool from_rng(uint8_t out[], unsigned n)
{
    uint32_t last = 0U;
    bool good;
    RCC->AHB2ENR |= RCC_AHB2ENR_RNG;
    RNG->CR = RNG_CR_RNGEN;
    good = rng_word(&last); /* the first word is dropped */
    for (unsigned i = 0U; good && (i < n); i += 4U) {
        uint32_t w = 0U;
        good = rng_word(&w) && (w != last);
        last = w;
        for (unsigned k = 0U; good && (k < 4U) && (i + k < n); k++) {
            out[i + k] = (uint8_t)(w >> (8U * k));
        }
    }
    RNG->CR = 0U;
    RCC->AHB2ENR &= ~RCC_AHB2ENR_RNG;
    return good;
}

static void from_noinit(uint8_t out[], unsigned n)
{
    static const uint8_t key[SIPHASH_KEY_LEN] = {'r', 'b', 'f', 'c', 't', 'l', ' ', 's',
                                                 'e', 'e', 'd', ' ', 'p', 'o', 'o', 'l'};
    uint32_t msg[POOL_WORDS + 3U];
    pool.starts++;
    msg[0] = pool.starts;
    msg[1] = TIM5->CNT;
    for (unsigned i = 0U; i < POOL_WORDS; i++) {
        msg[3U + i] = pool.pool[i];
    }
    /* the whole pool, the start counter and the time base go into every block; the pool is
     * then rewritten from the hash, so the next start begins from other words */
    for (unsigned i = 0U; (i < n) || (i < 8U * POOL_WORDS); i += 8U) {
        msg[2] = i / 8U;
        const uint64_t h = siphash24(key, (const uint8_t *)msg, sizeof msg);
        for (unsigned k = 0U; (k < 8U) && (i + k < n); k++) {
            out[i + k] = (uint8_t)(h >> (8U * k));
        }
        if (i / 8U < POOL_WORDS) {
            pool.pool[i / 8U] ^= (uint32_t)(h >> 32U) ^ (uint32_t)h;
        }
    }
}

void hal_random(uint8_t out[], unsigned n)
{
    if (from_rng(out, n)) {
        source = "rng";
    } else {
        from_noinit(out, n);
        source = "fallback: no RNG (.noinit counter)";
    }
}

const char *hal_random_source(void)
{
    return source;
}
