/** @file semihost.c @brief ARM semihosting calls (bkpt 0xAB), see semihost.h. */
#include "semihost.h"

#include <stdint.h>

static int semihost_call(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_write(const char *s)
{
    (void)semihost_call(0x04, s); /* SYS_WRITE0 */
}

void semihost_exit(int status)
{
    const uint32_t args[2] = {0x20026U, (uint32_t)status}; /* ADP_Stopped_ApplicationExit */
    (void)semihost_call(0x20, args);                       /* SYS_EXIT_EXTENDED */
    for (;;) {
    }
}
