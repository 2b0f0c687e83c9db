/**
 * @file options.c
 * @brief The Linux firmware's command line, see options.h: --help, every option's parse and
 *        range check, and the XCP secret file.
 */
#include "options.h"

#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "version.h"

void options_usage(FILE *to)
{
    fprintf(to,
            "usage: firmware -c CHANNEL --params PARAMS.json [--lockstep] [--rate HZ]\n"
            "                [--lockstep-timeout-ms MS] [--duration S] [--summary FILE]\n"
            "                [-i socketcan] [-b BITRATE] [--no-rt] [--cpu N] [--spin-us US]\n"
            "                [--quiet]\n"
            "                [--xcp-secret-file FILE] [--xcp-cmd-id ID] [--xcp-res-id ID]\n"
            "                [--xcp-max-load PCT] [--xcp-lockout-ms MS] [--no-xcp]\n"
            "       firmware --check --params PARAMS.json\n"
            "       firmware --version | --help\n"
            "\n"
            "Runs the controller firmware on Linux, talking the rbfctl CAN protocol\n"
            "(firmware/comm/rbfctl.dbc) on a SocketCAN interface. Options may be written\n"
            "--opt VALUE or --opt=VALUE.\n"
            "\n"
            "  -c, --channel IF   SocketCAN interface, e.g. vcan0 (create one: ip link add dev\n"
            "                     vcan0 type vcan && ip link set up vcan0); --can is an alias\n"
            "  -i, --interface I  python-can's name of the CAN backend: only socketcan here\n"
            "  -b, --bitrate N    bit/s, 10000..1000000; SocketCAN interfaces take theirs from\n"
            "                     'ip link set IF type can bitrate N', so this is only checked\n"
            "                     and reported (vcan has none)\n"
            "  -p, --params FILE  controller configuration (PARAMS.json, docs/params-json.md)\n"
            "      --check        load and validate --params, print the verdict, exit\n"
            "      --lockstep     tick on each complete plant sample instead of a timer\n"
            "      --rate HZ      control rate in real-time mode, (0, 100000], whole\n"
            "                     microseconds per period (default 1/ts_s of PARAMS). Each\n"
            "                     tick sends FW_SYNC; a sample that has not arrived by the\n"
            "                     next tick is waited for, up to 30%% of a period\n"
            "      --lockstep-timeout-ms MS  in lockstep, a time without a complete sample\n"
            "                     after which a tick counts towards the stale fault,\n"
            "                     (0, 60000] (default 50)\n"
            "      --duration S   stop after S seconds, [0, 1e9] (default 0: run until\n"
            "                     SIGINT/SIGTERM)\n"
            "      --summary FILE write the exit summary as JSON too\n"
            "      --no-rt        do not ask for SCHED_FIFO and mlockall\n"
            "      --cpu N        run on CPU N only (one this process may use)\n"
            "      --spin-us US   real time: wake US microseconds before each tick and\n"
            "                     busy-wait the rest, [0, period/2) (default 0: sleep to the\n"
            "                     tick); costs US per period of a core\n"
            "      --xcp-secret-file FILE  XCP seed & key secret, 32 hex digits; without it\n"
            "                     XCP measures (UPLOAD) but calibration and DAQ stay locked\n"
            "      --xcp-cmd-id ID, --xcp-res-id ID  XCP on CAN identifiers, master to slave\n"
            "                     and slave to master (default 0x7F0, 0x7F1; 11-bit, none\n"
            "                     of the protocol's)\n"
            "      --xcp-max-load PCT  bus load DAQ may bring the total to, [1, 100]\n"
            "                     (default 90), at --bitrate (default 1000000)\n"
            "      --xcp-lockout-ms MS  after a wrong key GET_SEED is refused for MS\n"
            "                     milliseconds of the clock, however fast samples come,\n"
            "                     [0, 60000] (default 10000)\n"
            "      --no-xcp       no XCP slave\n"
            "  -q, --quiet        no start-up lines\n"
            "  -V, --version      print the version and exit\n"
            "  -h, --help         this text\n"
            "\n"
            "Exit status: 0 after a clean stop (or --check accepted), 1 bad parameters,\n"
            "2 bad usage, 3 no CAN or a CAN read error, 4 the timer could not start.\n");
}

/* A number from the whole of text, finite, in [lo, hi] (lo excluded when lo_open). */
static int parse_number(const char *name, const char *text, double lo, double hi, int lo_open,
                        double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(text, &end);
    const int whole = (end != text) && (*end == '\0');
    const int in_range = lo_open ? ((v > lo) && (v <= hi)) : ((v >= lo) && (v <= hi));
    if (!whole || (errno == ERANGE) || !isfinite(v) || !in_range) {
        fprintf(stderr, "firmware: %s '%s': expected a number in %s%g, %g]\n", name, text,
                lo_open ? "(" : "[", lo, hi);
        return 0;
    }
    *out = v;
    return 1;
}

enum { OPT_LOCKSTEP = 256, OPT_RATE, OPT_TIMEOUT, OPT_DURATION, OPT_SUMMARY, OPT_NO_RT,
       OPT_CHECK, OPT_NO_XCP, OPT_XCP_SECRET, OPT_XCP_CMD, OPT_XCP_RES, OPT_XCP_LOAD,
       OPT_XCP_LOCKOUT,
       OPT_CPU, OPT_SPIN };

/* An 11-bit CAN identifier, decimal or 0x hex, from the whole of text. */
static int parse_id(const char *name, const char *text, double *out)
{
    char *end = NULL;
    errno = 0;
    const unsigned long v = strtoul(text, &end, 0);
    if ((end == text) || (*end != '\0') || (errno == ERANGE) || (v > 0x7FFUL) ||
        (text[0] == '-')) {
        fprintf(stderr, "firmware: %s '%s': expected an 11-bit CAN identifier, 0..0x7FF\n",
                name, text);
        return 0;
    }
    *out = (double)v;
    return 1;
}

/* The XCP secret: 32 hexadecimal digits in a file, whitespace ignored. */
int options_read_secret(const char *path, uint8_t out[SIPHASH_KEY_LEN])
{
    FILE *f = fopen(path, "r");
    unsigned n = 0U;
    int c;
    int good = (f != NULL);
    while (good && ((c = fgetc(f)) != EOF)) {
        if (isspace(c)) {
            continue;
        }
        const int digit = isdigit(c) ? (c - '0') : (isxdigit(c) ? (tolower(c) - 'a' + 10) : -1);
        good = (digit >= 0) && (n < 2U * SIPHASH_KEY_LEN);
        if (good) {
            out[n / 2U] = (uint8_t)((n % 2U == 0U) ? (digit << 4) : (out[n / 2U] | digit));
            n++;
        }
    }
    if (f != NULL) {
        (void)fclose(f);
    }
    if (!good || (n != 2U * SIPHASH_KEY_LEN)) {
        fprintf(stderr, "firmware: --xcp-secret-file %s: %s\n", path,
                (f == NULL) ? strerror(errno) : "expected 32 hexadecimal digits (16 bytes)");
        return 0;
    }
    return 1;
}

int options_parse(int argc, char **argv, options_t *o)
{
    static const struct option longs[] = {
        {"channel", required_argument, NULL, 'c'},
        {"can", required_argument, NULL, 'c'},
        {"interface", required_argument, NULL, 'i'},
        {"bitrate", required_argument, NULL, 'b'},
        {"params", required_argument, NULL, 'p'},
        {"check", no_argument, NULL, OPT_CHECK},
        {"lockstep", no_argument, NULL, OPT_LOCKSTEP},
        {"rate", required_argument, NULL, OPT_RATE},
        {"lockstep-timeout-ms", required_argument, NULL, OPT_TIMEOUT},
        {"duration", required_argument, NULL, OPT_DURATION},
        {"summary", required_argument, NULL, OPT_SUMMARY},
        {"no-rt", no_argument, NULL, OPT_NO_RT},
        {"no-xcp", no_argument, NULL, OPT_NO_XCP},
        {"xcp-secret-file", required_argument, NULL, OPT_XCP_SECRET},
        {"xcp-cmd-id", required_argument, NULL, OPT_XCP_CMD},
        {"xcp-res-id", required_argument, NULL, OPT_XCP_RES},
        {"xcp-max-load", required_argument, NULL, OPT_XCP_LOAD},
        {"xcp-lockout-ms", required_argument, NULL, OPT_XCP_LOCKOUT},
        {"cpu", required_argument, NULL, OPT_CPU},
        {"spin-us", required_argument, NULL, OPT_SPIN},
        {"quiet", no_argument, NULL, 'q'},
        {"version", no_argument, NULL, 'V'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    int ok = 1;
    int c;
    memset(o, 0, sizeof *o);
    o->lockstep_timeout_ms = 50.0;
    o->xcp_cmd_id = (double)APP_XCP_ID_CMD;
    o->xcp_res_id = (double)APP_XCP_ID_RES;
    o->xcp_max_load = 90.0;
    o->xcp_lockout_ms = 10000.0;
    o->cpu = -1.0;
    opterr = 0;
    while (ok && ((c = getopt_long(argc, argv, ":c:i:b:p:qVh", longs, NULL)) != -1)) {
        switch (c) {
        case 'c': o->channel = optarg; break;
        case 'p': o->params = optarg; break;
        case 'i':
            if (strcmp(optarg, "socketcan") != 0) {
                fprintf(stderr, "firmware: --interface '%s': this build speaks SocketCAN only "
                                "(-i socketcan)\n", optarg);
                ok = 0;
            }
            break;
        case 'b': ok = parse_number("--bitrate", optarg, 10000.0, 1000000.0, 0, &o->bitrate); break;
        case OPT_CHECK: o->check_only = 1; break;
        case OPT_LOCKSTEP: o->lockstep = 1; break;
        case OPT_RATE: ok = parse_number("--rate", optarg, 0.0, 100000.0, 1, &o->rate_hz); break;
        case OPT_TIMEOUT:
            ok = parse_number("--lockstep-timeout-ms", optarg, 0.0, 60000.0, 1,
                              &o->lockstep_timeout_ms);
            break;
        case OPT_DURATION:
            ok = parse_number("--duration", optarg, 0.0, 1e9, 0, &o->duration_s);
            break;
        case OPT_SUMMARY: o->summary = optarg; break;
        case OPT_NO_RT: o->no_rt = 1; break;
        case OPT_NO_XCP: o->no_xcp = 1; break;
        case OPT_XCP_SECRET: o->xcp_secret_file = optarg; break;
        case OPT_XCP_CMD: ok = parse_id("--xcp-cmd-id", optarg, &o->xcp_cmd_id); break;
        case OPT_XCP_RES: ok = parse_id("--xcp-res-id", optarg, &o->xcp_res_id); break;
        case OPT_XCP_LOAD:
            ok = parse_number("--xcp-max-load", optarg, 1.0, 100.0, 0, &o->xcp_max_load);
            break;
        case OPT_XCP_LOCKOUT:
            ok = parse_number("--xcp-lockout-ms", optarg, 0.0, 60000.0, 0, &o->xcp_lockout_ms);
            break;
        case OPT_CPU: ok = parse_number("--cpu", optarg, 0.0, 1023.0, 0, &o->cpu); break;
        case OPT_SPIN: ok = parse_number("--spin-us", optarg, 0.0, 1e6, 0, &o->spin_us); break;
        case 'q': o->quiet = 1; break;
        case 'V': printf("firmware (rbfctl) %s\n", RBFCTL_VERSION); exit(0);
        case 'h': options_usage(stdout); exit(0);
        case ':':
            fprintf(stderr, "firmware: option '%s' needs a value\n", argv[optind - 1]);
            ok = 0;
            break;
        default:
            fprintf(stderr, "firmware: unknown option '%s'\n", argv[optind - 1]);
            ok = 0;
            break;
        }
    }
    if (ok && (optind < argc)) {
        fprintf(stderr, "firmware: unexpected argument '%s'\n", argv[optind]);
        ok = 0;
    }
    if (ok && (o->params == NULL)) {
        fprintf(stderr, "firmware: --params is required\n");
        ok = 0;
    }
    if (ok && !o->check_only && (o->channel == NULL)) {
        fprintf(stderr, "firmware: -c/--channel is required (for example -c vcan0)\n");
        ok = 0;
    }
    return ok;
}

