/** @file hal_status.c @brief Last-error text of the Linux HAL. */
#include "hal_linux.h"

#include <stdarg.h>
#include <stdio.h>

static char last_error[512] = "no error";

const char *hal_last_error(void)
{
    return last_error;
}

void hal_set_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(last_error, sizeof last_error, fmt, ap);
    va_end(ap);
}
