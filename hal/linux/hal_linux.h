/** @file hal_linux.h @brief Internals shared by the Linux HAL files. */
#ifndef HAL_LINUX_H
#define HAL_LINUX_H

#include "hal_status.h"

/** Set the text hal_last_error() returns. */
void hal_set_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif /* HAL_LINUX_H */
