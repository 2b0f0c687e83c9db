/** @file test_params_json.c @brief PARAMS.json loader: good files load, bad ones name the
 *  field, and a file that is no parameter file (a device, a FIFO, a directory, one over
 *  PARAMS_FILE_LIMIT) is refused before it is read, naming the path and the limit. */
#define _XOPEN_SOURCE 700 /* mkdtemp, mkfifo, setrlimit, alarm: the hostile files (a host test) */

#include "test_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "params_json.h"

#define GOOD_REF " \"reference\": {\"amplitude\": [], \"omega_rad_s\": [], \"phase_rad\": [], \"offset\": 0},"
#define GOOD_HEAD GOOD_HEAD_NOREF GOOD_REF
#define GOOD_HEAD_NOREF                                                                          \
    "{\"format\": \"rbfctl-params/1\", \"order\": 2, \"ts_s\": 0.001, \"lambda\": 10,"            \
    " \"k_s\": 20, \"phi\": 0.01, \"s_lim\": 0.1, \"g_m\": 0.05, \"d\": 0.01, \"d_f\": 0.01,"     \
    " \"d_g\": 1e-4, \"adapt\": true, \"switching\": true, \"u_safe\": 0,"                        \
    " \"actuator\": {\"u_max\": 10, \"slew_per_s\": 1000, \"antiwindup\": \"freeze\"},"
#define GOOD_F                                                                                   \
    " \"f\": {\"centres\": [[0, 0], [1, 1]], \"sigma\": [0.5, [0.5, 1.0]],"                       \
    " \"theta0\": [0, 0, 0], \"lower\": [-1, -1, -1], \"upper\": [1, 1, 1], \"gamma\": 100,"      \
    " \"delta\": 0.1},"
#define GOOD_G                                                                                   \
    " \"g\": {\"centres\": [], \"sigma\": [], \"theta0\": [1], \"lower\": [0.5], \"upper\": [2],"  \
    " \"gamma\": [10], \"delta\": 0.1}}"

static void good_text_loads(void **state)
{
    (void)state;
    static app_config_t cfg;
    char err[256] = "";
    const bool ok = params_from_json(GOOD_HEAD GOOD_F GOOD_G, strlen(GOOD_HEAD GOOD_F GOOD_G), &cfg, err, sizeof err);
    const ctl_params_t p = cfg.ctl;
    if (!ok) {
        fail_msg("rejected: %s", err);
    }
    assert_int_equal(p.order, 2);
    assert_int_equal(p.f.n_neurons, 2);
    assert_near(p.f.sigma[0][1], 0.5f, 0.0f); /* scalar width applies to every axis */
    assert_near(p.f.sigma[1][1], 1.0f, 0.0f);
    assert_near(p.f.gamma[2], 100.0f, 0.0f);  /* scalar gain applies to every weight */
    assert_int_equal(p.g.n_neurons, 0);
    assert_int_equal(p.antiwindup, CTL_ANTIWINDUP_FREEZE);
    assert_near(p.u_min, -10.0f, 0.0f); /* no u_min: the symmetric range [-u_max, u_max] */
    assert_near(p.u_max, 10.0f, 0.0f);
    assert_int_equal(cfg.ref.n_sines, 0); /* defaults when absent */
    assert_int_equal(cfg.stale_periods, 5);
    assert_int_equal(cfg.telemetry_divider, 10);
}

static void shipped_paper_params_load(void **state)
{
    (void)state;
    static app_config_t cfg;
    char err[512] = "";
    if (!params_load_file("host_sim/scenarios/paper_params.json", &cfg, err, sizeof err)) {
        fail_msg("%s", err);
    }
    assert_int_equal(cfg.ctl.f.n_neurons, 8);
    assert_near(cfg.ctl.s_lim, 0.1f, 1e-9f);
}

static void expect_error(const char *text, const char *needle)
{
    static app_config_t p;
    char err[256] = "";
    if (params_from_json(text, strlen(text), &p, err, sizeof err)) {
        fail_msg("accepted, expected an error naming '%s'", needle);
    }
    if (strstr(err, needle) == NULL) {
        fail_msg("error '%s' does not mention '%s'", err, needle);
    }
}

#define ONE_SIDED(u_min)                                                                         \
    "{\"format\": \"rbfctl-params/1\", \"order\": 2, \"ts_s\": 0.001, \"lambda\": 10,"            \
    " \"k_s\": 20, \"phi\": 0.01, \"s_lim\": 0.1, \"g_m\": 0.05, \"d\": 0.01, \"d_f\": 0.01,"     \
    " \"d_g\": 1e-4, \"adapt\": true, \"switching\": true, \"u_safe\": 0,"                        \
    " \"actuator\": {\"u_min\": " u_min ", \"u_max\": 10, \"slew_per_s\": 1000},"                 \
    GOOD_REF GOOD_F GOOD_G

#define SIGNED(sign)                                                                             \
    "{\"format\": \"rbfctl-params/1\", \"order\": 2, \"ts_s\": 0.001, \"lambda\": 10,"            \
    " \"k_s\": 20, \"phi\": 0.01, \"s_lim\": 0.1, \"g_m\": 0.05, \"d\": 0.01, \"d_f\": 0.01,"     \
    " \"d_g\": 1e-4, \"adapt\": true, \"switching\": true, \"u_safe\": 0,"                        \
    " \"actuator\": {\"input_sign\": " sign ", \"u_max\": 10, \"slew_per_s\": 1000},"             \
    GOOD_REF GOOD_F GOOD_G

static void actuator_range_loads_and_is_checked(void **state)
{
    (void)state;
    static app_config_t cfg;
    char err[256] = "";
    const char *text = ONE_SIDED("0");
    if (!params_from_json(text, strlen(text), &cfg, err, sizeof err)) {
        fail_msg("rejected: %s", err);
    }
    assert_near(cfg.ctl.u_min, 0.0f, 0.0f);
    assert_near(cfg.ctl.u_max, 10.0f, 0.0f);
    expect_error(ONE_SIDED("\"low\""), "actuator.u_min");
    expect_error(ONE_SIDED("10"), "actuator.u_min");
    expect_error(ONE_SIDED("0.5"), "u_safe");
    /* the input sign: +1 when absent, -1 accepted, anything else named */
    assert_near(cfg.ctl.input_sign, 1.0f, 0.0f);
    const char *neg = SIGNED("-1");
    if (!params_from_json(neg, strlen(neg), &cfg, err, sizeof err)) {
        fail_msg("rejected: %s", err);
    }
    assert_near(cfg.ctl.input_sign, -1.0f, 0.0f);
    expect_error(SIGNED("2"), "actuator.input_sign");
    expect_error(SIGNED("true"), "actuator.input_sign");
}

static void reference_and_app_sections(void **state)
{
    (void)state;
    static app_config_t cfg;
    char err[256] = "";
    char buf[2048];
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD_NOREF GOOD_F,
                   " \"reference\": {\"amplitude\": [0.5, 0.1], \"omega_rad_s\": [1, 3],"
                   " \"phase_rad\": [0, 1], \"offset\": 0.2},"
                   " \"app\": {\"stale_periods\": 3, \"telemetry_divider\": 20},",
                   GOOD_G);
    if (!params_from_json(buf, strlen(buf), &cfg, err, sizeof err)) {
        fail_msg("rejected: %s", err);
    }
    assert_int_equal(cfg.ref.n_sines, 2);
    assert_near(cfg.ref.omega_rad_s[1], 3.0f, 0.0f);
    assert_near(cfg.ref.offset, 0.2f, 1e-7f);
    assert_int_equal(cfg.stale_periods, 3);
    assert_int_equal(cfg.telemetry_divider, 20);
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD_NOREF GOOD_F,
                   " \"reference\": {\"amplitude\": [0.5], \"omega_rad_s\": [1, 2],"
                   " \"phase_rad\": [0]},", GOOD_G);
    expect_error(buf, "reference.omega_rad_s: expected an array of 1 numbers");
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD_NOREF GOOD_F,
                   GOOD_REF " \"app\": {\"stale_periods\": 0},", GOOD_G);
    expect_error(buf, "app.stale_periods");
    /* no reference: an error, not a silent y_d = 0 */
    expect_error(GOOD_HEAD_NOREF GOOD_F GOOD_G, "reference: missing field");
    /* a reference whose third derivative overflows a float (order 2 needs y_d'') */
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD_NOREF GOOD_F,
                   " \"reference\": {\"amplitude\": [1e30], \"omega_rad_s\": [1e5],"
                   " \"phase_rad\": [0], \"offset\": 0},", GOOD_G);
    expect_error(buf, "reference: the reference is not finite");
}

/* What cJSON alone accepts and Python's json rejects, rejected here too. */
static void strict_json_rules(void **state)
{
    (void)state;
    static app_config_t p;
    char err[256] = "";
    char buf[2048];
    const char *good = GOOD_HEAD GOOD_F GOOD_G;
    (void)snprintf(buf, sizeof buf, "\xEF\xBB\xBF%s", good);
    expect_error(buf, "byte-order mark");
    (void)snprintf(buf, sizeof buf, "%s", good);
    char *order = strstr(buf, "\"order\": 2");
    assert_non_null(order);
    memcpy(order, "\"order\": 02", 11U);
    expect_error(buf, "'02' is not a JSON number");
    memcpy(order, "\"order\": 2.", 11U);
    expect_error(buf, "'2.' is not a JSON number");
    /* a duplicated key, at the top and inside a network */
    (void)snprintf(buf, sizeof buf, "{\"order\": 3,%s", good + 1);
    expect_error(buf, "order: duplicate key");
    (void)snprintf(buf, sizeof buf, "%s", good);
    char *delta = strstr(buf, "\"delta\": 0.1}");
    assert_non_null(delta);
    memcpy(delta, "\"lower\": 1  }", 13U);
    expect_error(buf, "f.lower: duplicate key");
    /* a key with an escaped NUL would read as "order" */
    (void)snprintf(buf, sizeof buf, "{\"order\\u0000x\": 2,%s", good + 1);
    expect_error(buf, "\\u0000");
    /* content after a NUL byte is not ignored: the length is what counts */
    const size_t n = strlen(good);
    memcpy(buf, good, n);
    buf[n] = '\0';
    memcpy(buf + n + 1U, "garbage", 8U);
    assert_false(params_from_json(buf, n + 8U, &p, err, sizeof err));
    assert_non_null(strstr(err, "NUL byte"));
    assert_true(params_from_json(buf, n, &p, err, sizeof err));
    /* not UTF-8, raw control characters, lone surrogates */
    (void)snprintf(buf, sizeof buf, "{\"comment\": \"\xC3\x28\",%s", good + 1);
    expect_error(buf, "not valid UTF-8");
    (void)snprintf(buf, sizeof buf, "{\"comment\": \"a\tb\",%s", good + 1);
    expect_error(buf, "raw control character");
    (void)snprintf(buf, sizeof buf, "{\"comment\": \"\\ud800\",%s", good + 1);
    expect_error(buf, "surrogate");
    (void)snprintf(buf, sizeof buf, "{\"comment\": \"\\ud83d\\ude00 ok\",%s", good + 1);
    if (!params_from_json(buf, strlen(buf), &p, err, sizeof err)) {
        fail_msg("a surrogate pair was rejected: %s", err);
    }
}



static void bad_texts_name_the_field(void **state)
{
    (void)state;
    expect_error("{", "not valid JSON");
    expect_error("[1, 2]", "top level");
    expect_error("{\"format\": \"other/1\"}", "format");
    expect_error(GOOD_HEAD GOOD_F GOOD_G "x", "not valid JSON");
    /* a misspelt field */
    expect_error("{\"format\": \"rbfctl-params/1\", \"k_S\": 1}", "k_S: unknown field");
    /* missing and mistyped fields */
    expect_error("{\"format\": \"rbfctl-params/1\", \"order\": 2}", "ts_s: missing field");
    expect_error("{\"format\": \"rbfctl-params/1\", \"order\": 2.5}", "order");
    expect_error("{\"format\": \"rbfctl-params/1\", \"order\": 9}", "order");
    /* replace pieces of the good file */
    char buf[2048];
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD, GOOD_F,
                   " \"g\": {\"centres\": [], \"sigma\": [], \"theta0\": [1], \"lower\": [0.5],"
                   " \"upper\": [2, 3], \"gamma\": 1, \"delta\": 0.1}}");
    expect_error(buf, "g.upper: expected an array of 1 numbers");
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD,
                   " \"f\": {\"centres\": [[0, 0], [1]], \"sigma\": [1, 1], \"theta0\": [0, 0, 0],"
                   " \"lower\": [-1, -1, -1], \"upper\": [1, 1, 1], \"gamma\": 1, \"delta\": 0.1},",
                   GOOD_G);
    expect_error(buf, "f.centres[1]");
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD,
                   " \"f\": {\"centres\": [[0, 0]], \"sigma\": [1], \"theta0\": [0, \"a\"],"
                   " \"lower\": [-1, -1], \"upper\": [1, 1], \"gamma\": 1, \"delta\": 0.1},",
                   GOOD_G);
    expect_error(buf, "f.theta0[1]: expected a number");
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD,
                   " \"f\": {\"centres\": [[0, 0]], \"sigma\": [1], \"theta0\": [0, 1e39],"
                   " \"lower\": [-1, -1], \"upper\": [1, 1], \"gamma\": 1, \"delta\": 0.1},",
                   GOOD_G);
    expect_error(buf, "f.theta0[1]: 1e+39 is not a finite single-precision number");
    /* structurally fine, rejected by ctl_validate with the reason */
    (void)snprintf(buf, sizeof buf, "%s%s%s", GOOD_HEAD, GOOD_F,
                   " \"g\": {\"centres\": [], \"sigma\": [], \"theta0\": [1], \"lower\": [0.05],"
                   " \"upper\": [2], \"gamma\": 1, \"delta\": 0.1}}");
    expect_error(buf, "g box widened by delta contains zero");
    (void)snprintf(buf, sizeof buf, "%s", GOOD_HEAD GOOD_F GOOD_G);
    char *slim = strstr(buf, "\"s_lim\": 0.1");
    assert_non_null(slim);
    memcpy(slim, "\"s_lim\": .01", 12U);
    expect_error(buf, "not valid JSON"); /* .01 is not JSON */
    memcpy(slim, "\"s_lim\": 0.0", 12U);
    expect_error(buf, "s_lim must be > phi");
}

static void missing_file_says_so(void **state)
{
    (void)state;
    static app_config_t p;
    char err[256] = "";
    assert_false(params_load_file("/nonexistent/params.json", &p, err, sizeof err));
    assert_non_null(strstr(err, "/nonexistent/params.json: cannot open"));
}

static void expect_file_refused(const char *path, const char *needle)
{
    static app_config_t p;
    char err[512] = "";
    if (params_load_file(path, &p, err, sizeof err)) {
        fail_msg("%s: loaded, expected '%s'", path, needle);
    }
    if ((strstr(err, path) != err) || (strstr(err, needle) == NULL)) {
        fail_msg("'%s' does not start with the path %s and name '%s'", err, path, needle);
    }
}

/* A copy of the good text padded with spaces (still one JSON document) to size bytes. */
static void write_padded(const char *path, size_t size)
{
    const char *text = GOOD_HEAD GOOD_F GOOD_G;
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1U, strlen(text), f), strlen(text));
    for (size_t n = strlen(text); n < size; n++) {
        assert_int_equal(fputc(' ', f), ' ');
    }
    assert_int_equal(fclose(f), 0);
}

/* /dev/zero used to be read without end (realloc doubling until memory ran out), a FIFO
 * without a writer blocked the open for ever, a directory gave "read error" and a file of
 * any size was read whole. Each is refused now, before it is read, naming the path and why
 * (the same limit as host_sim's PARAMS_LIMIT, host_sim/support/files.py). Bounded here as
 * the Python suite bounds its readers: the address space to 1 GiB and 30 s of time, so that
 * an unbounded reader fails this test instead of taking the machine's memory or hanging. */
static struct rlimit as_before;
static char dir[] = "/tmp/rbfctl-params-XXXXXX";

static int bound_the_process(void **state)
{
    (void)state;
    if (getrlimit(RLIMIT_AS, &as_before) != 0) {
        return -1;
    }
    struct rlimit as = as_before;
    if ((as.rlim_cur == RLIM_INFINITY) || (as.rlim_cur > ((rlim_t)1 << 30))) {
        as.rlim_cur = (rlim_t)1 << 30;
    }
    if ((as.rlim_max != RLIM_INFINITY) && (as.rlim_cur > as.rlim_max)) {
        as.rlim_cur = as.rlim_max;
    }
    (void)alarm(30U);
    return ((setrlimit(RLIMIT_AS, &as) == 0) && (mkdtemp(dir) != NULL)) ? 0 : -1;
}

/* Whatever the test left, and the process unbounded again. */
static int unbound_the_process(void **state)
{
    (void)state;
    char path[128];
    (void)snprintf(path, sizeof path, "%s/fifo.json", dir);
    (void)unlink(path);
    (void)snprintf(path, sizeof path, "%s/big.json", dir);
    (void)unlink(path);
    (void)rmdir(dir);
    (void)alarm(0U);
    return (setrlimit(RLIMIT_AS, &as_before) == 0) ? 0 : -1;
}

static void hostile_files_are_refused(void **state)
{
    (void)state;
    char path[128];
    expect_file_refused("/dev/zero", "/dev/zero: is a device, not a parameter file");
    expect_file_refused(dir, ": is a directory, not a parameter file");
    (void)snprintf(path, sizeof path, "%s/fifo.json", dir);
    assert_int_equal(mkfifo(path, 0600), 0);
    expect_file_refused(path, ": is a FIFO, not a parameter file");
    assert_int_equal(unlink(path), 0);
    /* over the limit by one byte: refused; at the limit: loaded */
    (void)snprintf(path, sizeof path, "%s/big.json", dir);
    write_padded(path, (size_t)PARAMS_FILE_LIMIT + 1U);
    expect_file_refused(path, ": 4194305 bytes, more than a parameter file may have (4194304 "
                              "bytes)");
    write_padded(path, (size_t)PARAMS_FILE_LIMIT);
    static app_config_t cfg;
    char err[512] = "";
    if (!params_load_file(path, &cfg, err, sizeof err)) {
        fail_msg("a file of exactly PARAMS_FILE_LIMIT bytes: %s", err);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(good_text_loads),
        cmocka_unit_test(shipped_paper_params_load),
        cmocka_unit_test(actuator_range_loads_and_is_checked),
        cmocka_unit_test(reference_and_app_sections),
        cmocka_unit_test(bad_texts_name_the_field),
        cmocka_unit_test(strict_json_rules),
        cmocka_unit_test(missing_file_says_so),
        cmocka_unit_test_setup_teardown(hostile_files_are_refused, bound_the_process,
                                        unbound_the_process),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
