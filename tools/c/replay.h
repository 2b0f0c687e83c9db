/**
 * @file replay.h
 * @brief The CSV replay of ctl_replay as a function of streams, so that the fuzzer
 *        (tests/fuzz/fuzz_replay.c) drives the very code the tool runs. Host-side only.
 */
#ifndef REPLAY_H
#define REPLAY_H

#include <stdio.h>

#include "ctl.h"

/**
 * Read the CSV of ctl_replay (header with t, x1..xn, yd0..ydn, then one row per period)
 * from in, step a fresh controller made from p on every row, and write the record CSV to
 * out; messages go to err. Not reentrant (static line buffer and controller).
 * @return 0 ok, 1 the controller could not be initialised, 2 a bad CSV (err says where)
 */
int replay_stream(const ctl_params_t *p, FILE *in, FILE *out, FILE *err);

#endif /* REPLAY_H */
