/**
 * @file fuzz.h
 * @brief The one entry point every harness here defines (libFuzzer's), and the check that
 *        stops a run when a property fails (an abort: the sanitizers and libFuzzer report it).
 */
#ifndef FUZZ_H
#define FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_CHECK(cond)                                                                        \
    do {                                                                                        \
        if (!(cond)) {                                                                          \
            fprintf(stderr, "%s:%d: property failed: %s\n", __FILE__, __LINE__, #cond);         \
            abort();                                                                            \
        }                                                                                       \
    } while (0)

#endif /* FUZZ_H */
