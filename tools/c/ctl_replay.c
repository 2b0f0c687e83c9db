/**
 * @file ctl_replay.c
 * @brief ctl_replay PARAMS.json < IN.csv > OUT.csv: replay recorded inputs through the
 *        firmware control core and write every output.
 *
 * Input CSV: a header row naming at least t, x1..xn, yd0..ydn (other columns are ignored),
 * then one row per control period; t in seconds, increasing. NaN/Inf in x or yd are passed to
 * the controller, which rejects them (status column). Output CSV: the columns of ctl_record.h.
 * Exit status: 0 on success, 1 on a bad parameter file, 2 on a bad CSV or usage.
 * ctl_replay --version prints the project's version (firmware/version.h), --help the usage.
 */
#include <stdio.h>
#include <string.h>

#include "params_json.h"
#include "replay.h"
#include "version.h"

static void usage(FILE *to)
{
    fprintf(to,
            "usage: ctl_replay PARAMS.json < IN.csv > OUT.csv\n"
            "       ctl_replay --version | --help\n"
            "\n"
            "Replays recorded inputs through the firmware control core (the same code that\n"
            "runs on the target) and writes every output of every step.\n"
            "\n"
            "  PARAMS.json  controller configuration (format rbfctl-params/1, docs/params-json.md)\n"
            "  IN.csv       header row with t, x1..xn, yd0..ydn (n = order in PARAMS.json);\n"
            "               t in seconds, increasing; other columns are ignored\n"
            "  OUT.csv      t,u,u_law,u_c,u_sw,S,S_delta,f_hat,den,flags,status,\n"
            "               theta_f_0..,theta_g_0..,clamps_f,clamps_g,rejected\n"
            "\n"
            "  -V, --version  print the version and exit\n"
            "  -h, --help     print this and exit\n"
            "\n"
            "Exit status: 0 ok, 1 bad PARAMS.json, 2 bad usage or bad CSV.\n");
}

int main(int argc, char **argv)
{
    char err[512];
    static app_config_t cfg;

    if ((argc == 2) && ((strcmp(argv[1], "--help") == 0) || (strcmp(argv[1], "-h") == 0))) {
        usage(stdout);
        return 0;
    }
    if ((argc == 2) && ((strcmp(argv[1], "--version") == 0) || (strcmp(argv[1], "-V") == 0))) {
        printf("ctl_replay (rbfctl) %s\n", RBFCTL_VERSION);
        return 0;
    }
    if ((argc == 2) && (argv[1][0] == '-') && (argv[1][1] != '\0')) {
        fprintf(stderr, "ctl_replay: unknown option '%s' (see ctl_replay --help)\n", argv[1]);
        return 2;
    }
    if (argc != 2) {
        usage(stderr);
        return 2;
    }
    if (!params_load_file(argv[1], &cfg, err, sizeof err)) {
        fprintf(stderr, "ctl_replay: %s\n", err);
        return 1;
    }
    return replay_stream(&cfg.ctl, stdin, stdout, stderr);
}
