/**
 * @file app_xcp.h
 * @brief The application's side of XCP (app.c; the HAL checks its XCP options with
 *        app_xcp_config_valid()): the access table of measurable
 *        and calibratable objects, the slave's configuration, and the calibration pages.
 *
 * The XCP address space is the app_t itself, at its own address: an XCP address is the
 * address of a byte of the app_t (the HAL's global rbfctl_app), as the ELF's symbols give it,
 * so the A2L files (host_sim/xcp/a2l.py, from the ELF's DWARF) and a2ltool --update agree. It
 * needs the app_t below 4 GiB: the MCU's SRAM, the Linux firmware linked non-PIE. An app_t
 * above 4 GiB (a test's stack) gets address 0 for its first byte instead. The table lists
 * what may be read (the controller's output, estimates, counters, the state and reference,
 * the build identity epk) and what may be calibrated (the working page, a ctl_tuning_t).
 */
#ifndef APP_XCP_H
#define APP_XCP_H

#include "app.h"

/** The access table: offsets into app_t, sizes, XCP_ACCESS_* (what the A2L describes). */
extern const xcp_object_t app_xcp_objects[];
extern const uint16_t app_xcp_n_objects;

/** Does cfg describe an XCP slave that can work (ids, bitrate, load, the clock and random
 *  source)? Off is valid. */
bool app_xcp_config_valid(const app_xcp_config_t *cfg);

/** Start the slave of a (after a->ctl is initialised) and the pages from the controller. */
void app_xcp_init(app_t *a, const app_xcp_config_t *cfg);

/** At the start of a tick: a pending calibration takes effect. */
void app_xcp_apply(app_t *a);

#endif /* APP_XCP_H */
