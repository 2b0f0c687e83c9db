/**
 * @file app_xcp.h
 * @brief The application's side of XCP (app.c; the HAL checks its XCP options with
 *        app_xcp_config_valid()): the access table of measurable
 *        and calibratable objects, the slave's configuration, and the calibration pages.
 *
 * The XCP address space is the app_t itself: an address is a byte offset into it (the A2L
 * files are generated from the ELF's DWARF description of app_t, host_sim/xcp/a2l.py). The table
 * lists what may be read (the controller's output, estimates, counters, the state and
 * reference) and what may be calibrated (the working page, a ctl_tuning_t).
 */
#ifndef APP_XCP_H
#define APP_XCP_H

#include "app.h"

/** Does cfg describe an XCP slave that can work (ids, bitrate, load)? Off is valid. */
bool app_xcp_config_valid(const app_xcp_config_t *cfg);

/** Start the slave of a (after a->ctl is initialised) and the pages from the controller. */
void app_xcp_init(app_t *a, const app_xcp_config_t *cfg);

/** At the start of a tick: a pending calibration takes effect. */
void app_xcp_apply(app_t *a);

#endif /* APP_XCP_H */
