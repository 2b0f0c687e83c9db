/**
 * @file driver.c
 * @brief A stand-in for libFuzzer where clang is not installed: runs every file of the corpus
 *        folders given, then random mutations of them (byte flips, inserts, deletes, splices)
 *        until the time budget is spent. No coverage feedback, so it finds less than
 *        libFuzzer and adds nothing to the corpus; under ASan and UBSan all the same.
 *
 *   fuzz_X -max_total_time=SECONDS [-seed=N] CORPUS_DIR...   (the libFuzzer flags it reads)
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fuzz.h"

#define MAX_INPUTS 4096
#define MAX_SIZE 65536

static uint8_t *inputs[MAX_INPUTS];
static size_t sizes[MAX_INPUTS];
static size_t n_inputs;

static uint32_t rng_state = 2463534242U;

static uint32_t rng(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

static void load_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (d == NULL) {
        fprintf(stderr, "driver: cannot open corpus folder %s\n", dir);
        exit(2);
    }
    for (struct dirent *e = readdir(d); (e != NULL) && (n_inputs < MAX_INPUTS); e = readdir(d)) {
        char path[4096];
        if (e->d_name[0] == '.') {
            continue;
        }
        (void)snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        FILE *f = fopen(path, "rb");
        if (f == NULL) {
            continue;
        }
        uint8_t *buf = malloc(MAX_SIZE);
        if (buf == NULL) {
            (void)fclose(f);
            exit(2);
        }
        sizes[n_inputs] = fread(buf, 1U, MAX_SIZE, f);
        inputs[n_inputs++] = buf;
        (void)fclose(f);
    }
    (void)closedir(d);
}

static size_t mutate(uint8_t *buf, size_t len)
{
    const unsigned edits = 1U + rng() % 8U;
    for (unsigned k = 0U; k < edits; k++) {
        const uint32_t what = rng() % 5U;
        const size_t at = (len > 0U) ? (rng() % len) : 0U;
        if ((what == 0U) && (len > 0U)) {
            buf[at] ^= (uint8_t)(1U << (rng() % 8U));
        } else if ((what == 1U) && (len > 0U)) {
            buf[at] = (uint8_t)rng();
        } else if ((what == 2U) && (len < MAX_SIZE)) {
            memmove(&buf[at + 1U], &buf[at], len - at);
            buf[at] = (uint8_t)"0123456789.-+eE\"{}[],: \\u\x00"[rng() % 27U];
            len++;
        } else if ((what == 3U) && (len > 0U)) {
            memmove(&buf[at], &buf[at + 1U], len - at - 1U);
            len--;
        } else if (n_inputs > 0U) { /* splice a piece of another input in */
            const size_t j = rng() % n_inputs;
            const size_t from = (sizes[j] > 0U) ? (rng() % sizes[j]) : 0U;
            size_t n = (sizes[j] - from) % 64U;
            n = (len + n > MAX_SIZE) ? (MAX_SIZE - len) : n;
            memmove(&buf[at + n], &buf[at], len - at);
            memcpy(&buf[at], &inputs[j][from], n);
            len += n;
        } else {
            /* nothing to edit */
        }
    }
    return len;
}

int main(int argc, char **argv)
{
    double seconds = 10.0;
    for (int i = 1; i < argc; i++) {
        if (strncmp(argv[i], "-max_total_time=", 16) == 0) {
            seconds = atof(argv[i] + 16);
        } else if (strncmp(argv[i], "-seed=", 6) == 0) {
            rng_state = (uint32_t)strtoul(argv[i] + 6, NULL, 10) | 1U;
        } else if (argv[i][0] != '-') {
            load_dir(argv[i]);
        } else {
            /* other libFuzzer flags mean nothing here */
        }
    }
    for (size_t i = 0U; i < n_inputs; i++) {
        (void)LLVMFuzzerTestOneInput(inputs[i], sizes[i]);
    }
    static uint8_t buf[MAX_SIZE];
    unsigned long runs = n_inputs;
    const clock_t end = clock() + (clock_t)(seconds * (double)CLOCKS_PER_SEC);
    while ((n_inputs > 0U) && (clock() < end)) {
        const size_t j = rng() % n_inputs;
        memcpy(buf, inputs[j], sizes[j]);
        const size_t len = mutate(buf, sizes[j]);
        (void)LLVMFuzzerTestOneInput(buf, len);
        runs++;
    }
    printf("driver: %lu runs over %zu corpus inputs in %.0f s, no property failed\n", runs,
           n_inputs, seconds);
    return 0;
}
