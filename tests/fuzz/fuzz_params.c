/** @file fuzz_params.c @brief PARAMS.json text into the C loader; an accepted file must make a
 *  controller that keeps its properties over a few steps. */
#include <string.h>

#include "params_json.h"
#include "props.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static app_config_t cfg;
    static ctl_t c;
    char err[256];
    if (!params_from_json((const char *)data, size, &cfg, err, sizeof err)) {
        FUZZ_CHECK(memchr(err, '\0', sizeof err) != NULL && err[0] != '\0');
        return 0;
    }
    FUZZ_CHECK(ctl_init(&c, &cfg.ctl) == CTL_OK);
    float x[CTL_MAX_ORDER] = {0.1f, -0.2f, 0.3f, -0.4f};
    float yd[CTL_MAX_ORDER + 1] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (uint64_t k = 1U; k <= 8U; k++) {
        ctl_output_t o;
        (void)ctl_step(&c, k * 1000U, x, yd, &o);
        check_step(&c, &o);
        x[0] += 0.05f;
    }
    return 0;
}
