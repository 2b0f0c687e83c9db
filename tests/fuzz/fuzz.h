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

#ifdef FUZZ_WITH_PAPER_CONFIG
#include "params_json.h"

/** The shipped controller (host_sim/scenarios/paper_params.json), loaded on first use. */
static inline const app_config_t *paper_config(void)
{
    static app_config_t cfg;
    static int loaded = 0;
    char err[256];
    if (!loaded) {
        FUZZ_CHECK(params_load_file("host_sim/scenarios/paper_params.json", &cfg, err,
                                    sizeof err));
        loaded = 1;
    }
    return &cfg;
}
#endif

#endif /* FUZZ_H */
