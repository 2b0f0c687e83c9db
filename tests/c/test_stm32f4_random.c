/**
 * @file test_stm32f4_random.c
 * @brief The MCU's random source for the XCP seeds (hal/stm32f4/hal_random.c) on the host
 *        against stand-in registers: when the RNG gives nothing good (never ready, a seed or
 *        clock error, the same word twice), the .noinit fallback is used and named, and two
 *        starts never get the same bytes; the RNG's clock is switched off again.
 *
 * The stand-in RNG is plain memory: its data register reads the same word every time, so
 * the peripheral's good path (words that change) can only run on a board.
 */
#include "test_common.h"

#include "hal_random.h"
#include "hal_timer.h"
#include "stm32f4_fake.h"

uint64_t hal_time_us(void)
{
    return 0U; /* the HAL's bounded waits are not used here */
}

static int reset(void **state)
{
    (void)state;
    memset(&fake_hw, 0, sizeof fake_hw);
    return 0;
}

static void an_rng_that_never_gets_ready_falls_back_and_says_so(void **state)
{
    (void)state;
    uint8_t a[16];
    uint8_t b[16];
    hal_random(a, sizeof a);
    assert_string_equal(hal_random_source(), "fallback: no RNG (.noinit counter)");
    hal_random(b, sizeof b); /* the next start: the counter moved */
    assert_memory_not_equal(a, b, sizeof a);
    assert_int_equal(fake_hw.rcc.AHB2ENR & RCC_AHB2ENR_RNG, 0U); /* its clock off again */
    assert_int_equal(fake_hw.rng.CR, 0U);
}

static void a_seed_error_or_a_repeated_word_is_not_taken(void **state)
{
    (void)state;
    uint8_t a[16];
    fake_hw.rng.SR = RNG_SR_DRDY | RNG_SR_SECS;
    fake_hw.rng.DR = 0x12345678U;
    hal_random(a, sizeof a);
    assert_string_equal(hal_random_source(), "fallback: no RNG (.noinit counter)");
    fake_hw.rng.SR = RNG_SR_DRDY; /* ready, but the same word each time */
    hal_random(a, sizeof a);
    assert_string_equal(hal_random_source(), "fallback: no RNG (.noinit counter)");
    for (unsigned i = 0U; i + 4U <= sizeof a; i += 4U) {
        uint32_t w;
        memcpy(&w, &a[i], 4U);
        assert_int_not_equal(w, 0x12345678U); /* none of the stuck word came through */
    }
}

static void odd_lengths_are_filled_whole(void **state)
{
    (void)state;
    uint8_t a[11];
    memset(a, 0xEE, sizeof a);
    hal_random(a, 7U);
    assert_int_equal(a[7], 0xEE); /* nothing past n */
    hal_random(a, 0U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(an_rng_that_never_gets_ready_falls_back_and_says_so, reset),
        cmocka_unit_test_setup(a_seed_error_or_a_repeated_word_is_not_taken, reset),
        cmocka_unit_test_setup(odd_lengths_are_filled_whole, reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
