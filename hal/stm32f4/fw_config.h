/**
 * @file fw_config.h
 * @brief The configuration compiled into the MCU image: generated from PARAMS.json by
 *        tools/target/make_config.py into build/target/fw_config.c (`make target`).
 */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

#include "app.h"

/** The application's configuration; app_init() validates it at boot like any other. */
extern const app_config_t fw_config;

/** Where it came from (a PARAMS.json path or a scenario case), for the boot banner. */
extern const char fw_config_source[];

/** The image's build identity (its EPK, main.c), which the configuration hands to XCP. */
extern const char rbfctl_epk[];

#endif /* FW_CONFIG_H */
