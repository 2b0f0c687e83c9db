/**
 * @file ctl_record.h
 * @brief The one definition of a recorded controller step: column names and values.
 *
 * ctl_replay writes these columns to CSV and the SIL library hands the same values to Python,
 * so the two can never disagree on the layout. Host-side only.
 *
 * Columns: t, u, u_law, u_c, u_sw, S, S_delta, f_hat, den, flags, status,
 * theta_f_0..theta_f_{Hf}, theta_g_0..theta_g_{Hg}, clamps_f, clamps_g, rejected.
 */
#ifndef CTL_RECORD_H
#define CTL_RECORD_H

#include <stddef.h>

#include "ctl.h"

/** Upper bound on the number of columns for any configuration. */
#define CTL_RECORD_MAX_COLUMNS (14 + 2 * CTL_MAX_THETA)

/** Number of columns for this controller's sizes. */
unsigned ctl_record_columns(const ctl_t *c);

/** Name of column i (0-based) into buf; returns false when i is out of range. */
int ctl_record_name(const ctl_t *c, unsigned i, char *buf, size_t len);

/** Values of all columns after a step at time t_s; returns the count written to vals. */
unsigned ctl_record_values(const ctl_t *c, double t_s, const ctl_output_t *o, double vals[]);

/** The event counters of c in the order of ctl_counters_t (the SIL shims' layout). */
void ctl_record_counters(const ctl_t *c, unsigned long long out[10]);

#endif /* CTL_RECORD_H */
