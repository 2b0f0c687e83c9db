/** @file replay.c @brief The CSV replay behind ctl_replay, see replay.h. */
#include "replay.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_record.h"

/* The latest time a row may have, s: 9e18 us is below 2^63 us. */
#define REPLAY_T_MAX_S 9.0e12
#define MAX_LINE 16384
#define MAX_FIELDS 256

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

int replay_stream(const ctl_params_t *p, FILE *in, FILE *out, FILE *err)
{
    static char line[MAX_LINE];
    char *fields[MAX_FIELDS];
    static ctl_t ctl;
    if (ctl_init(&ctl, p) != CTL_OK) {
        fprintf(err, "ctl_replay: cannot initialise the controller\n");
        return 1;
    }
    const unsigned n = p->order;

    if (fgets(line, sizeof line, in) == NULL) {
        fprintf(err, "ctl_replay: in: empty input, expected a CSV header row\n");
        return 2;
    }
    const int n_header = split(line, fields);
    if (n_header < 0) {
        fprintf(err, "ctl_replay: line 1: more than %d columns\n", MAX_FIELDS);
        return 2;
    }
    int col_t = find_column(fields, n_header, "t");
    int col_x[CTL_MAX_ORDER];
    int col_yd[CTL_MAX_ORDER + 1];
    char name[16];
    if (col_t < 0) {
        fprintf(err, "ctl_replay: line 1: header has no column 't'\n");
        return 2;
    }
    for (unsigned i = 0U; i < n; i++) {
        (void)snprintf(name, sizeof name, "x%u", i + 1U);
        col_x[i] = find_column(fields, n_header, name);
        if (col_x[i] < 0) {
            fprintf(err, "ctl_replay: line 1: header has no column '%s' (order %u needs x1..x%u)\n",
                    name, n, n);
            return 2;
        }
    }
    for (unsigned i = 0U; i <= n; i++) {
        (void)snprintf(name, sizeof name, "yd%u", i);
        col_yd[i] = find_column(fields, n_header, name);
        if (col_yd[i] < 0) {
            fprintf(err, "ctl_replay: line 1: header has no column '%s' (order %u needs yd0..yd%u)\n",
                    name, n, n);
            return 2;
        }
    }

    const unsigned n_cols = ctl_record_columns(&ctl);
    for (unsigned i = 0U; i < n_cols; i++) {
        (void)ctl_record_name(&ctl, i, name, sizeof name);
        fprintf(out, "%s%s", (i == 0U) ? "" : ",", name);
    }
    fprintf(out, "\n");

    unsigned long line_no = 1UL;
    while (fgets(line, sizeof line, in) != NULL) {
        line_no++;
        if (strchr(line, '\n') == NULL && !feof(in)) {
            fprintf(err, "ctl_replay: line %lu: longer than %d characters\n", line_no, MAX_LINE - 1);
            return 2;
        }
        if (trim(line)[0] == '\0') {
            continue;
        }
        const int nf = split(line, fields);
        if (nf != n_header) {
            fprintf(err, "ctl_replay: line %lu: %d fields, the header has %d\n", line_no, nf,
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
            fprintf(err, "ctl_replay: line %lu, column t: '%s' is not a time in seconds "
                            "from 0 to %g\n", line_no, fields[col_t], REPLAY_T_MAX_S);
            return 2;
        }
        for (unsigned i = 0U; i < n; i++) {
            if (!parse_number(fields[col_x[i]], &v)) {
                fprintf(err, "ctl_replay: line %lu, column x%u: '%s' is not a number\n", line_no,
                        i + 1U, fields[col_x[i]]);
                return 2;
            }
            x[i] = (float)v;
        }
        for (unsigned i = 0U; i <= n; i++) {
            if (!parse_number(fields[col_yd[i]], &v)) {
                fprintf(err, "ctl_replay: line %lu, column yd%u: '%s' is not a number\n", line_no,
                        i, fields[col_yd[i]]);
                return 2;
            }
            yd[i] = (float)v;
        }
        ctl_output_t o;
        double vals[CTL_RECORD_MAX_COLUMNS];
        const uint64_t t_us = (uint64_t)llround(t * 1e6);
        (void)ctl_step(&ctl, t_us, x, yd, &o);
        const unsigned k = ctl_record_values(&ctl, t, &o, vals);
        for (unsigned i = 0U; i < k; i++) {
            fprintf(out, "%s%.9g", (i == 0U) ? "" : ",", vals[i]);
        }
        fprintf(out, "\n");
    }
    if (ferror(in)) {
        fprintf(err, "ctl_replay: in: read error\n");
        return 2;
    }
    fprintf(err,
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
