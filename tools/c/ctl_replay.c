/**
 * @file ctl_replay.c
 * @brief ctl_replay PARAMS.json < IN.csv > OUT.csv: replay recorded inputs through the
 *        firmware control core and write every output.
 *
 * Input CSV: a header row naming at least t, x1..xn, yd0..ydn (other columns are ignored),
 * then one row per control period; t in seconds, increasing. NaN/Inf in x or yd are passed to
 * the controller, which rejects them (status column). Output CSV: the columns of ctl_record.h.
 * Exit status: 0 on success, 1 on a bad parameter file, 2 on a bad CSV or usage.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "ctl_record.h"

/* The latest time a row may have, s: 9e18 us is below 2^63 us. */
#define REPLAY_T_MAX_S 9.0e12
#include "params_json.h"

#define MAX_LINE 16384
#define MAX_FIELDS 256

static void usage(FILE *to)
{
    fprintf(to,
            "usage: ctl_replay PARAMS.json < IN.csv > OUT.csv\n"
            "\n"
            "Replays recorded inputs through the firmware control core (the same code that\n"
            "runs on the target) and writes every output of every step.\n"
            "\n"
            "  PARAMS.json  controller configuration (format rbfctl-params/1, see README)\n"
            "  IN.csv       header row with t, x1..xn, yd0..ydn (n = order in PARAMS.json);\n"
            "               t in seconds, increasing; other columns are ignored\n"
            "  OUT.csv      t,u,u_law,u_c,u_sw,S,S_delta,f_hat,den,flags,status,\n"
            "               theta_f_0..,theta_g_0..,clamps_f,clamps_g,rejected\n"
            "\n"
            "Exit status: 0 ok, 1 bad PARAMS.json, 2 bad usage or bad CSV.\n");
}

static char *trim(char *s)
{
    while ((*s == ' ') || (*s == '\t')) {
        s++;
    }
    size_t n = strlen(s);
    while ((n > 0U) && ((s[n - 1U] == ' ') || (s[n - 1U] == '\t') || (s[n - 1U] == '\r') ||
                        (s[n - 1U] == '\n'))) {
        s[--n] = '\0';
    }
    return s;
}

/* Split a line in place at commas. Returns the field count, or -1 if over MAX_FIELDS. */
static int split(char *line, char *fields[])
{
    int n = 0;
    char *p = line;
    for (;;) {
        if (n >= MAX_FIELDS) {
            return -1;
        }
        char *comma = strchr(p, ',');
        if (comma != NULL) {
            *comma = '\0';
        }
        fields[n++] = trim(p);
        if (comma == NULL) {
            break;
        }
        p = comma + 1;
    }
    return n;
}

static int find_column(char *fields[], int n, const char *name)
{
    int at = -1;
    for (int i = 0; i < n; i++) {
        if (strcmp(fields[i], name) == 0) {
            at = i;
        }
    }
    return at;
}

static int parse_number(const char *text, double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(text, &end);
    if ((end == text) || (*end != '\0')) {
        return 0;
    }
    *out = v;
    return 1;
}

int main(int argc, char **argv)
{
    static char line[MAX_LINE];
    char *fields[MAX_FIELDS];
    char err[512];
    static app_config_t cfg;
    static ctl_t ctl;

    if ((argc == 2) && ((strcmp(argv[1], "--help") == 0) || (strcmp(argv[1], "-h") == 0))) {
        usage(stdout);
        return 0;
    }
    if (argc != 2) {
        usage(stderr);
        return 2;
    }
    if (!params_load_file(argv[1], &cfg, err, sizeof err)) {
        fprintf(stderr, "ctl_replay: %s\n", err);
        return 1;
    }
    const ctl_params_t params = cfg.ctl;
    if (ctl_init(&ctl, &params) != CTL_OK) {
        fprintf(stderr, "ctl_replay: %s: cannot initialise the controller\n", argv[1]);
        return 1;
    }
    const unsigned n = params.order;

    if (fgets(line, sizeof line, stdin) == NULL) {
        fprintf(stderr, "ctl_replay: stdin: empty input, expected a CSV header row\n");
        return 2;
    }
    const int n_header = split(line, fields);
    if (n_header < 0) {
        fprintf(stderr, "ctl_replay: line 1: more than %d columns\n", MAX_FIELDS);
        return 2;
    }
    int col_t = find_column(fields, n_header, "t");
    int col_x[CTL_MAX_ORDER];
    int col_yd[CTL_MAX_ORDER + 1];
    char name[16];
    if (col_t < 0) {
        fprintf(stderr, "ctl_replay: line 1: header has no column 't'\n");
        return 2;
    }
    for (unsigned i = 0U; i < n; i++) {
        (void)snprintf(name, sizeof name, "x%u", i + 1U);
        col_x[i] = find_column(fields, n_header, name);
        if (col_x[i] < 0) {
            fprintf(stderr, "ctl_replay: line 1: header has no column '%s' (order %u needs x1..x%u)\n",
                    name, n, n);
            return 2;
        }
    }
    for (unsigned i = 0U; i <= n; i++) {
        (void)snprintf(name, sizeof name, "yd%u", i);
        col_yd[i] = find_column(fields, n_header, name);
        if (col_yd[i] < 0) {
            fprintf(stderr, "ctl_replay: line 1: header has no column '%s' (order %u needs yd0..yd%u)\n",
                    name, n, n);
            return 2;
        }
    }

    const unsigned n_cols = ctl_record_columns(&ctl);
    for (unsigned i = 0U; i < n_cols; i++) {
        (void)ctl_record_name(&ctl, i, name, sizeof name);
        printf("%s%s", (i == 0U) ? "" : ",", name);
    }
    printf("\n");

    unsigned long line_no = 1UL;
    while (fgets(line, sizeof line, stdin) != NULL) {
        line_no++;
        if (strchr(line, '\n') == NULL && !feof(stdin)) {
            fprintf(stderr, "ctl_replay: line %lu: longer than %d characters\n", line_no, MAX_LINE - 1);
            return 2;
        }
        if (trim(line)[0] == '\0') {
            continue;
        }
        const int nf = split(line, fields);
        if (nf != n_header) {
            fprintf(stderr, "ctl_replay: line %lu: %d fields, the header has %d\n", line_no, nf,
                    n_header);
            return 2;
        }
        double t = 0.0;
        double v = 0.0;
        float x[CTL_MAX_ORDER];
        float yd[CTL_MAX_ORDER + 1];
        /* t_us = round(t * 1e6) must fit the int64 of llround(): t <= REPLAY_T_MAX_S */
        if (!parse_number(fields[col_t], &t) || !isfinite(t) || (t < 0.0) ||
            (t > REPLAY_T_MAX_S)) {
            fprintf(stderr, "ctl_replay: line %lu, column t: '%s' is not a time in seconds "
                            "from 0 to %g\n", line_no, fields[col_t], REPLAY_T_MAX_S);
            return 2;
        }
        for (unsigned i = 0U; i < n; i++) {
            if (!parse_number(fields[col_x[i]], &v)) {
                fprintf(stderr, "ctl_replay: line %lu, column x%u: '%s' is not a number\n", line_no,
                        i + 1U, fields[col_x[i]]);
                return 2;
            }
            x[i] = (float)v;
        }
        for (unsigned i = 0U; i <= n; i++) {
            if (!parse_number(fields[col_yd[i]], &v)) {
                fprintf(stderr, "ctl_replay: line %lu, column yd%u: '%s' is not a number\n", line_no,
                        i, fields[col_yd[i]]);
                return 2;
            }
            yd[i] = (float)v;
        }
        ctl_output_t out;
        double vals[CTL_RECORD_MAX_COLUMNS];
        const uint64_t t_us = (uint64_t)llround(t * 1e6);
        (void)ctl_step(&ctl, t_us, x, yd, &out);
        const unsigned k = ctl_record_values(&ctl, t, &out, vals);
        for (unsigned i = 0U; i < k; i++) {
            printf("%s%.9g", (i == 0U) ? "" : ",", vals[i]);
        }
        printf("\n");
    }
    if (ferror(stdin)) {
        fprintf(stderr, "ctl_replay: stdin: read error\n");
        return 2;
    }
    fprintf(stderr,
            "ctl_replay: %u steps, %u rejected (non-finite %u, time %u, numeric %u), "
            "clamps f %u g %u, switching %u, limited mag %u slew %u\n",
            (unsigned)ctl.count.steps,
            (unsigned)(ctl.count.rejected_nonfinite + ctl.count.rejected_time +
                       ctl.count.numeric_faults),
            (unsigned)ctl.count.rejected_nonfinite, (unsigned)ctl.count.rejected_time,
            (unsigned)ctl.count.numeric_faults, (unsigned)ctl.count.clamps_f,
            (unsigned)ctl.count.clamps_g, (unsigned)ctl.count.switching_steps,
            (unsigned)ctl.count.mag_limited_steps, (unsigned)ctl.count.slew_limited_steps);
    return 0;
}
