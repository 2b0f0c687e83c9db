/**
 * @file hal_random.c
 * @brief Random bytes from the Linux kernel (hal_random.h): getrandom(2), which blocks only
 *        until the kernel's pool is first seeded at boot. Fallback when it fails (a kernel
 *        older than 3.17, a seccomp filter): /dev/urandom; when that fails too, the clock's
 *        nanoseconds and the process id mixed by SipHash (distinct between starts, but
 *        guessable: hal_random_source() then says "clock-pid").
 */
#include "hal_random.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include "siphash.h"

static const char *source = "none";

static int from_getrandom(uint8_t out[], unsigned n)
{
    unsigned got = 0U;
    while (got < n) {
        const ssize_t r = getrandom(&out[got], n - got, 0);
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            return 0;
        }
        got += (unsigned)r;
    }
    return 1;
}

static int from_urandom(uint8_t out[], unsigned n)
{
    FILE *f = fopen("/dev/urandom", "rb");
    int good = 0;
    if (f != NULL) {
        good = (fread(out, 1U, n, f) == n);
        (void)fclose(f);
    }
    return good;
}

static void from_clock(uint8_t out[], unsigned n)
{
    struct timespec ts;
    uint8_t key[SIPHASH_KEY_LEN] = {0U};
    uint64_t msg[3];
    (void)clock_gettime(CLOCK_REALTIME, &ts);
    msg[0] = (uint64_t)ts.tv_sec;
    msg[1] = (uint64_t)ts.tv_nsec;
    msg[2] = (uint64_t)getpid();
    for (unsigned i = 0U; i < n; i++) {
        key[0] = (uint8_t)(i / 8U);
        const uint64_t h = siphash24(key, (const uint8_t *)msg, sizeof msg);
        out[i] = (uint8_t)(h >> (8U * (i % 8U)));
    }
}

void hal_random(uint8_t out[], unsigned n)
{
    if (from_getrandom(out, n)) {
        source = "getrandom";
    } else if (from_urandom(out, n)) {
        source = "/dev/urandom";
    } else {
        from_clock(out, n);
        source = "clock-pid";
    }
}

const char *hal_random_source(void)
{
    return source;
}
