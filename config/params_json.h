/**
 * @file params_json.h
 * @brief Host-side loader of PARAMS.json, the controller configuration file (docs/params-json.md).
 *
 * Not firmware: uses the C library and cJSON, allocates while parsing. The loader checks the
 * file's structure (types, array sizes, known field names, single-precision range), then
 * runs ctl_validate_at() and reference_valid() so that one call answers "is this a usable
 * controller?". Every error message names the field (for example "f.lower[3]").
 */
#ifndef PARAMS_JSON_H
#define PARAMS_JSON_H

#include <stdbool.h>
#include <stddef.h>

#include "app.h"

/**
 * Parse len bytes of JSON text into *cfg: the controller (cfg->ctl), the required "reference"
 * and the optional "app" settings (stale_periods 5, telemetry_divider 10).
 * The text must be strict RFC 8259 JSON (json_strict.h: no BOM, no NUL, UTF-8, JSON numbers
 * only) with no key twice in one object, the same rules as host_sim/sil/params.py.
 * The XCP settings are not in the file: cfg->xcp is all zero (off) on success, for the HAL
 * to fill in. On failure returns false and writes a message to err; *cfg is then untouched.
 */
bool params_from_json(const char *text, size_t len, app_config_t *cfg, char *err, size_t errlen);

/**
 * The field a ctl_where_t names, as PARAMS.json spells it: "f.sigma[2][0]", "g.lower[0]",
 * "actuator.u_max", "ts_s". Always NUL-terminates out (len > 0).
 */
void params_format_where(const ctl_where_t *w, char *out, size_t len);

/** The most bytes a PARAMS.json may have: 4 MiB, host_sim's PARAMS_LIMIT
 *  (host_sim/support/files.py); a 64-neuron file is about 60 KB. */
#define PARAMS_FILE_LIMIT 4194304U

/**
 * Read and parse a file. Only a regular file of at most PARAMS_FILE_LIMIT bytes is read: a
 * device (/dev/zero), a FIFO, a socket or a directory is refused before it is read (a FIFO
 * is opened without waiting for a writer), as is a file over the limit, also one that grows
 * past it while it is read. On failure returns false and writes a message that starts with
 * the path: "PATH: is a FIFO, not a parameter file", "PATH: 5000000 bytes, more than a
 * parameter file may have (4194304 bytes)", "PATH: cannot open (does the file exist?)", or
 * the loader's own message (params_from_json).
 */
bool params_load_file(const char *path, app_config_t *cfg, char *err, size_t errlen);

#endif /* PARAMS_JSON_H */
