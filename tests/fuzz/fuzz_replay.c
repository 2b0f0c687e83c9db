/** @file fuzz_replay.c @brief Arbitrary CSV text through ctl_replay's own reader (replay.c)
 *  with the shipped controller: an error or rows, never a crash. */
#include <stdio.h>
#include <string.h>

#define FUZZ_WITH_PAPER_CONFIG
#include "fuzz.h"
#include "replay.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    FILE *in = fmemopen((void *)(uintptr_t)data, size, "r");
    FILE *sink = fopen("/dev/null", "w");
    FUZZ_CHECK((sink != NULL));
    if (in == NULL) { /* fmemopen refuses size 0 on some C libraries */
        (void)fclose(sink);
        return 0;
    }
    const int rc = replay_stream(&paper_config()->ctl, in, sink, sink);
    FUZZ_CHECK((rc == 0) || (rc == 2));
    (void)fclose(in);
    (void)fclose(sink);
    return 0;
}
