/**
 * @file options.h
 * @brief The Linux firmware's command line (hal/linux/main.c): what it can be told, parsed
 *        and checked before anything is opened. Linux backend only.
 */
#ifndef OPTIONS_H
#define OPTIONS_H

#include <stdint.h>
#include <stdio.h>

#include "siphash.h"

typedef struct {
    const char *channel;
    const char *params;
    const char *summary;
    int lockstep;
    int check_only;
    double rate_hz;
    double lockstep_timeout_ms;
    double duration_s;
    double bitrate;
    int quiet;
    int no_rt;
    int no_xcp;
    const char *xcp_secret_file;
    double xcp_cmd_id;
    double xcp_res_id;
    double xcp_max_load;
    double xcp_lockout_ms;
    double cpu;     /* -1: not pinned */
    double spin_us;
} options_t;

/** Print the --help text to `to`. */
void options_usage(FILE *to);

/** Parse argv into *o (defaults first). Returns 1 to run, 0 when an option is wrong (what
 *  and why printed to stderr). --help and --version print and exit(0) here. */
int options_parse(int argc, char **argv, options_t *o);

/** The XCP secret in the file path: 32 hexadecimal digits, whitespace ignored. Returns 1, or
 *  0 with the reason printed to stderr. */
int options_read_secret(const char *path, uint8_t out[SIPHASH_KEY_LEN]);

#endif /* OPTIONS_H */
