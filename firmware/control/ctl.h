/**
 * @file ctl.h
 * @brief Switching robust adaptive RBF controller (Theorem 1): parameters, validation,
 *        one step per control period.
 *
 * Usage: fill a ctl_params_t, call ctl_init() once (it validates every field and returns a
 * named error code), then call ctl_step() once per period Ts with the sample time, the
 * measured state and the reference with its n derivatives.
 *
 * This header is the controller's whole manual; two files implement it. ctl_validate.c:
 * ctl_validate_at(), ctl_validate() and ctl_status_str() (the codes' text). ctl.c: ctl_init(),
 * ctl_step() with the adaptation (17), the anti-windup decision and the discrete switching
 * action, ctl_safe_step(), ctl_hold(), ctl_theta_f_size() and ctl_theta_g_size(). The equations they
 * compose are in law.c ((16)-(21)), metric.c (S), rbf.c ((3)-(5)), projection.c ((10)-(11))
 * and actuator.c (the limits).
 *
 * All state lives in the caller-owned ctl_t; nothing is allocated, no globals hold state.
 * ctl_init() and ctl_step() are reentrant for distinct ctl_t objects. ctl_step() is meant to
 * run from the control interrupt: its loops run at most CTL_MAX_ORDER * CTL_MAX_NEURONS times
 * and never blocks. A ctl_t must not be stepped from two contexts at once.
 *
 * Anti-windup policy (CTL_ANTIWINDUP_FREEZE, the default): in a period where the magnitude or
 * slew limit changes the law's command, the estimates are not updated (conditional
 * integration). CTL_ANTIWINDUP_UC holds them only when u_c itself is beyond a limit: (17)
 * adapts on u_c, so a limit reached only because of u_sw leaves it adapting, also while the
 * switching term is applied. The paper's law assumes no actuator limits; with
 * CTL_ANTIWINDUP_NONE the estimates keep adapting to the unapplied command, as in the paper.
 * CTL_FLAG_FROZEN and the frozen_steps counter mean that the adaptation was held (never set
 * when adapt is off).
 *
 * Time is an unsigned count of microseconds (a float clock in seconds would lose millisecond
 * resolution after about 4.5 hours). Bad input: a sample with a NaN or infinite state or
 * reference value, or a time not after the previous accepted sample, is rejected: the step
 * returns a CTL_REJECT_* code, applies the safe output, leaves the estimates untouched and
 * counts it. A step whose law evaluates to a non-finite number (overflow from huge inputs)
 * is treated the same way (CTL_REJECT_NUMERIC); never at rest: a set ctl_validate() accepts
 * steps without it wherever |S| <= S_LIM with k^T e = 0 and y_d^(n) = 0 (the state on a
 * constant reference, S = 0, among them), whatever the state and the estimates within
 * Omega_delta (see ctl_validate_at). The safe output (ctl_safe_step) holds the last applied command
 * for safe_hold_periods periods, then moves it to u_safe by at most slew_per_s * Ts a period:
 * actuators are slew-limited for a reason. With safe_jump (an emergency stop) it goes to
 * u_safe at once, and CTL_FLAG_JUMP says so in the period it moves the command.
 *
 * Retuned limits (tuning.h, XCP calibration): a retune may narrow [u_min, u_max] under the
 * last applied command. From the next period every output is within the new range: the
 * law's command (ctl_step, through actuator_limit), the safe output's hold and its move to
 * u_safe (ctl_safe_step, also on a rejected sample) and the application's hold (ctl_hold).
 * Where the range is within one slew step of the last command it is met at the slew limit
 * (flagged CTL_FLAG_MAG_LIMIT); further away no command meets both, and the command goes to
 * the range's end nearest the last one at once: a jump, flagged CTL_FLAG_JUMP with
 * CTL_FLAG_MAG_LIMIT in that period only; the slew limit applies again from there. u_safe
 * is within the new range (ctl_validate: CTL_ERR_SAFE_OUTPUT). A widened range changes no
 * command: the law's slews to it at the slew limit, without a jump.
 *
 * Gaps: the step takes the period to be ts_s whatever the time since the last accepted
 * sample. After a gap the slew limit allows slew_per_s * ts_s, not slew_per_s times the gap
 * (so a late sample never makes the command jump), and the adaptation makes one Euler step
 * of ts_s (no catch-up). A gap that matters is the application's stale fault (app.h: the safe
 * output after stale_periods ticks without a fresh sample); the estimates are then neither
 * reset nor frozen, and adaptation resumes with the next accepted sample.
 */
#ifndef CTL_H
#define CTL_H

#include <stdbool.h>
#include <stdint.h>

#include "actuator.h"
#include "ctl_config.h"
#include "metric.h"
#include "rbf.h"

/** Result codes: 0 is success, negative values name what was wrong. */
typedef enum {
    CTL_OK = 0,
    CTL_ERR_NULL = -1,         /**< a pointer argument was NULL */
    CTL_ERR_NONFINITE = -2,    /**< a parameter is NaN or infinite */
    CTL_ERR_ORDER = -3,        /**< order outside 1..CTL_MAX_ORDER */
    CTL_ERR_PERIOD = -4,       /**< ts_s outside [CTL_TS_MIN_S, CTL_TS_MAX_S] */
    CTL_ERR_GAIN = -5,         /**< lambda < 0 or k_s <= 0 */
    CTL_ERR_PHI = -6,          /**< phi <= 0 */
    CTL_ERR_S_LIM = -7,        /**< s_lim <= phi (Theorem 1 needs S_LIM > Phi) */
    CTL_ERR_G_MIN = -8,        /**< g_m <= 0 (A1) */
    CTL_ERR_BOUND = -9,        /**< d, d_f or d_g negative */
    CTL_ERR_NEURONS = -10,     /**< a network has more than CTL_MAX_NEURONS neurons */
    CTL_ERR_WIDTH = -11,       /**< a width sigma is <= 0 or its reciprocal overflows */
    CTL_ERR_BOX = -12,         /**< lower > upper, or theta0 outside [lower, upper] (A4) */
    CTL_ERR_DELTA = -13,       /**< projection band delta <= 0 */
    CTL_ERR_GAMMA = -14,       /**< an adaptation gain <= 0 */
    CTL_ERR_G_BOX_ZERO = -15,  /**< a g-box whose Omega_delta contains zero (A7) */
    CTL_ERR_ACTUATOR = -16,    /**< u_max <= 0, slew_per_s <= 0 or unknown anti-windup */
    CTL_ERR_SAFE_OUTPUT = -17, /**< u_safe outside [u_min, u_max] */
    CTL_ERR_OMEGA_OVERFLOW = -30,  /**< lower - delta or upper + delta is not a finite float */
    CTL_ERR_SWITCH_OVERFLOW = -31, /**< sum M_i, or D_f sum M_f / g_m, or D_g sum M_g / g_m of
                                        (19) is not a finite float, or u_sw (19) at the
                                        largest |u_c| (CTL_ERR_UC_OVERFLOW), or u_c + u_sw
                                        there, overflows; field d_f or d_g */
    CTL_ERR_LAMBDA_OVERFLOW = -32, /**< binom(n-1, i) lambda^i (the metric's coefficients) or
                                        lambda^n overflows */
    CTL_ERR_SLEW_STEP = -33,       /**< slew_per_s * ts_s, the largest step per period, is
                                        below FLT_MIN (a denormal, or 0) or overflows */
    CTL_ERR_REFERENCE = -34,       /**< app_init: the reference has a non-finite field, or
                                        it or one of its n derivatives can overflow */
    CTL_ERR_APP_CONFIG = -35,      /**< app_init: stale_periods or telemetry_divider is 0,
                                        or the XCP settings cannot work
                                        (app_xcp_config_valid) */
    CTL_ERR_SWITCH_MODE = -36,     /**< switching_mode is neither discrete nor paper */
    CTL_ERR_ACTUATOR_RANGE = -37,  /**< u_min >= u_max: the actuator range is empty */
    CTL_ERR_INPUT_SIGN = -38,      /**< input_sign is neither +1 nor -1 */
    /* The law's bounds (ctl_validate_at: "what a step computes"): each names the field. */
    CTL_ERR_G_MIN_BOX = -39,       /**< g_m > sum_i max(|a_gi|, |b_gi|): no estimate in the g
                                        box reaches g_m, |theta_g^T xi_g| < g_m everywhere
                                        (A1 with A4); field g_m */
    CTL_ERR_F_HAT_OVERFLOW = -40,  /**< the largest |f_hat|, sum_i max(|a_fi - delta|,
                                        |b_fi + delta|) over Omega_delta, overflows; field:
                                        the f bound of the largest term */
    CTL_ERR_DEN_OVERFLOW = -41,    /**< the largest denominator of (18), sum_i max(b_gi +
                                        delta, g_m), or the correction (20)-(21) overflows:
                                        |C_i| <= g_m / min |theta_gi| + 1 over Omega_delta,
                                        and, for a negative entry, its numerator g_m + |a_gi -
                                        delta|; field: g.upper[i] (the denominator), the end
                                        nearest zero, or g.lower[i] (the numerator) */
    CTL_ERR_UC_OVERFLOW = -42,     /**< the largest |u_c| in the region, (max |f_hat| +
                                        K_S S_LIM + D) / g_m, overflows; field: the largest
                                        of the three (the f bound, k_s or d) */
    CTL_ERR_RATE_OVERFLOW = -43,   /**< an adaptation rate (17) in the region overflows:
                                        gamma_fi (S_LIM - Phi), or gamma_gi (S_LIM - Phi)
                                        (g_m / min |theta_gi| + 1) |u_c|, when adapt is on;
                                        field f.gamma[i] or g.gamma[i] */
    CTL_ERR_SLEW_RESOLUTION = -44, /**< slew_per_s * ts_s cannot move a command of magnitude
                                        max(|u_min|, |u_max|) in single precision (u + step
                                        == u there: the command could never move); field
                                        actuator.slew_per_s */
    CTL_REJECT_NONFINITE = -20, /**< step: NaN or Inf in x or yd; safe output */
    CTL_REJECT_TIME = -21,      /**< step: t not after the previous accepted t; safe output */
    CTL_REJECT_NUMERIC = -22    /**< step: the law overflowed to a non-finite value; safe output */
} ctl_status_t;

/** Shortest and longest control period accepted: time is counted in microseconds. */
#define CTL_TS_MIN_S 1e-6f
#define CTL_TS_MAX_S 3600.0f

/** Which switching action the law applies, and when (see CTL_FLAG_SWITCHING). */
typedef enum {
    CTL_SWITCHING_DISCRETE = 0, /**< default: the discrete-time action (discrete_switching),
                                     applied when the predicted |S| of the next sample
                                     exceeds the aim S_LIM - (S_LIM - Phi) / 10 */
    CTL_SWITCHING_PAPER = 1     /**< (16) and (19) as printed: the relay of the paper,
                                     applied while |S| > S_LIM */
} ctl_switching_mode_t;

/** What the adaptation does while an actuator limit is active. */
typedef enum {
    CTL_ANTIWINDUP_FREEZE = 0, /**< hold the estimates whenever a limit changed the command
                                    (default) */
    CTL_ANTIWINDUP_NONE = 1,   /**< adapt as the paper does, ignoring the limits */
    CTL_ANTIWINDUP_UC = 2      /**< hold them only while u_c itself is beyond a limit (its
                                    magnitude, or its step from the last command): a
                                    saturation that u_sw causes does not stop (17) */
} ctl_antiwindup_t;

/** One RBF network's shape, initial estimates, box and adaptation gains. */
typedef struct {
    uint8_t n_neurons;                           /**< H, 0..CTL_MAX_NEURONS (0: bias only) */
    float centre[CTL_MAX_NEURONS][CTL_MAX_ORDER]; /**< c_ij, units of x_j */
    float sigma[CTL_MAX_NEURONS][CTL_MAX_ORDER];  /**< widths sigma_ij > 0, units of x_j */
    float theta0[CTL_MAX_THETA]; /**< initial estimates (H weights, then the bias), in the box */
    float lower[CTL_MAX_THETA];  /**< box lower bounds a_i (A4) */
    float upper[CTL_MAX_THETA];  /**< box upper bounds b_i >= a_i */
    float gamma[CTL_MAX_THETA];  /**< adaptation gains gamma_i > 0, 1/s per unit of regressor */
    float delta;                 /**< projection band, > 0 */
} ctl_net_params_t;

/** Complete controller configuration. Entries past the used sizes are ignored. */
typedef struct {
    uint8_t order;     /**< plant order n, 1..CTL_MAX_ORDER */
    float ts_s;        /**< control period Ts, s, in [CTL_TS_MIN_S, CTL_TS_MAX_S] */
    float lambda;      /**< error filter pole, 1/s, >= 0 */
    float k_s;         /**< K_S, 1/s, > 0 */
    float phi;         /**< boundary layer Phi, units of S, > 0 */
    float s_lim;       /**< switching threshold S_LIM > Phi (the discrete mode aims inside
                            it) */
    float g_m;         /**< lower bound of g(x), > 0 (A1) */
    float d;           /**< D, disturbance bound used in u_c, >= 0 */
    float d_f;         /**< D_f, regressor error bound for f (A5), >= 0 */
    float d_g;         /**< D_g, regressor error bound for g (A6), >= 0 */
    bool adapt;        /**< run the adaptation (17); false keeps theta0 */
    bool switching;    /**< apply u_sw when switching_mode says (CTL_FLAG_SWITCHING); false
                            gives u = u_c */
    ctl_switching_mode_t switching_mode; /**< the paper's relay or the discrete-time action */
    float input_sign;  /**< +1 or -1, the sign of g over the region: the law is designed for
                            the input v = input_sign * u, whose gain input_sign * g is > 0,
                            and the command u = input_sign * v is limited to [u_min, u_max]
                            (PARAMS.json: actuator.input_sign, default +1) */
    float u_min;       /**< actuator lower limit, < u_max (PARAMS.json: actuator.u_min,
                            default -u_max, the symmetric range) */
    float u_max;       /**< actuator upper limit, > 0 */
    float slew_per_s;  /**< actuator slew-rate limit, units/s, > 0 */
    ctl_antiwindup_t antiwindup; /**< adaptation policy while limited */
    float u_safe;      /**< command the safe output moves to, in [u_min, u_max] (also
                            after a retune of the range) */
    uint16_t safe_hold_periods; /**< periods the last applied command is held after a
                                     rejected sample (or a stale fault), before the move to
                                     u_safe at the slew limit; 0..65535 */
    bool safe_jump;    /**< emergency stop: go to u_safe in one period, past the slew limit
                            (flagged CTL_FLAG_JUMP) */
    ctl_net_params_t f; /**< network for f(x) */
    ctl_net_params_t g; /**< network for g(x) */
} ctl_params_t;

/** Event counters. They only ever increase (and wrap at 2^32). */
typedef struct {
    uint32_t steps;              /**< accepted steps */
    uint32_t rejected_nonfinite; /**< CTL_REJECT_NONFINITE */
    uint32_t rejected_time;      /**< CTL_REJECT_TIME */
    uint32_t numeric_faults;     /**< CTL_REJECT_NUMERIC */
    uint32_t clamps_f;           /**< Omega_delta safety clamps of theta_f entries */
    uint32_t clamps_g;           /**< Omega_delta safety clamps of theta_g entries */
    uint32_t switching_steps;    /**< steps with u_sw applied */
    uint32_t mag_limited_steps;  /**< steps where the magnitude limit was active */
    uint32_t slew_limited_steps; /**< steps where the slew limit was active */
    uint32_t frozen_steps;       /**< steps where anti-windup held the estimates */
} ctl_counters_t;

/** Output flags (ctl_output_t.flags). */
#define CTL_FLAG_SWITCHING 0x01U   /**< u_sw applied this step (switching on). Paper mode:
                                        |S| > S_LIM, (16). Discrete mode: the predicted |S|
                                        of the next sample exceeds the aim S_LIM - (S_LIM -
                                        Phi) / 10 (discrete_switching, law.h), whatever |S|
                                        is now */
#define CTL_FLAG_MAG_LIMIT 0x02U   /**< magnitude limit active; on the safe output and the
                                        hold (ctl_safe_step, ctl_hold): a retuned range
                                        moved the command */
#define CTL_FLAG_SLEW_LIMIT 0x04U  /**< slew-rate limit active */
#define CTL_FLAG_FROZEN 0x08U      /**< adaptation held by the anti-windup policy */
#define CTL_FLAG_SAFE 0x10U        /**< the safe output ran this period (ctl_safe_step): a
                                        rejected sample (status CTL_REJECT_*), or the
                                        application's stale fault; u is the held command,
                                        a step of it towards u_safe, or u_safe */
#define CTL_FLAG_CLAMPED 0x20U     /**< the Omega_delta safety clamp acted this step */
#define CTL_FLAG_JUMP 0x40U        /**< the command moved by more than the slew limit
                                        (slew_per_s * ts_s) this period, on any path; only
                                        (1) with safe_jump on, the safe output moved it to
                                        u_safe at once (it was not already u_safe), or
                                        (2) a retune narrowed [u_min, u_max] more than one
                                        slew step away from the last command, which went to
                                        the range's nearest end (with CTL_FLAG_MAG_LIMIT).
                                        FW_ACTUATOR: PROTO_STATUS_JUMP */
#define CTL_FLAG_SAFE_JUMP CTL_FLAG_JUMP /**< the same bit, under its former name */

/** Everything one step computed. On a rejected step u is the safe output, u_law = u, flags
 *  and status are set and every other field is 0. */
typedef struct {
    float u;        /**< command to apply, after the actuator limits */
    float u_law;    /**< command of the law before the limits: u_c, or u_c + u_sw (16) */
    float u_c;      /**< adaptive term (18) */
    float u_sw;     /**< switching term as applied, 0 when not: (19) in paper mode, the
                         discrete action (bounded by (19)'s amplitude) in discrete mode */
    float s;        /**< tracking error metric S */
    float s_delta;  /**< boundary-layer metric S_Delta */
    float f_hat;    /**< theta_f^T xi_f */
    float den;      /**< theta_g^T (xi_g + C), >= g_m */
    uint32_t flags; /**< CTL_FLAG_* */
    ctl_status_t status; /**< CTL_OK or a CTL_REJECT_* code */
} ctl_output_t;

/** Controller state. Treat as opaque except for reading theta_* and count. */
typedef struct {
    ctl_params_t p;            /**< validated copy of the parameters */
    metric_coeffs_t metric;    /**< coefficients of S */
    rbf_net_t net_f;           /**< f network shape */
    rbf_net_t net_g;           /**< g network shape */
    float sum_mf;              /**< sum_i max(|a_fi|, |b_fi|) for (19) */
    float sum_mg;              /**< sum_i max(|a_gi|, |b_gi|) for (19) */
    float theta_f[CTL_MAX_THETA]; /**< current f estimates */
    float theta_g[CTL_MAX_THETA]; /**< current g estimates */
    float u_prev;              /**< last applied command */
    uint32_t safe_periods;     /**< safe-output periods in a row (0 after an accepted step) */
    float sw_s_prev;           /**< discrete mode: S of the last accepted step */
    float sw_model_prev;       /**< discrete mode: -K_S S - D sat(S/Phi) of that step */
    float sw_v_prev;           /**< discrete mode: u applied - u_c of that step */
    bool sw_valid;             /**< discrete mode: the three above hold the last period */
    uint64_t t_prev_us;        /**< time of the last accepted sample, us */
    bool started;              /**< a sample has been accepted */
    ctl_counters_t count;      /**< event counters */
} ctl_t;

/** Where ctl_validate_at() found its fault, named as in PARAMS.json ("f.lower[3]"). */
typedef struct {
    char net;          /**< 'f' or 'g' for a field of a network, 0 for any other field */
    const char *field; /**< field name ("lower", "sigma", "ts_s", "actuator.u_max"), never NULL;
                            "" when no field is at fault */
    int index;         /**< element (the neuron, for centres and sigma), -1 for a scalar or
                            a whole field ("g.centres" of CTL_ERR_NEURONS) */
    int col;           /**< state index within a centre or width, else -1 */
} ctl_where_t;

/**
 * Check every parameter, and the quantities the step derives from them (Omega_delta, the
 * metric's coefficients, the switching gain, the slew step), without touching any controller.
 * Checks run in this order: scalars (order first), network sizes, finiteness, widths, f box,
 * g box (each: order, theta0 inside, delta, gamma, Omega_delta), g sign, switching mode and
 * actuator (the slew step: finite, >= FLT_MIN, and moving a command of the largest magnitude
 * of the range: CTL_ERR_SLEW_RESOLUTION), derived quantities: the metric's coefficients, the
 * gains of (19), then the law's bounds over the region where the step must compute (|S| <=
 * S_LIM, k^T e = 0, y_d^(n) = 0, any state, any estimates within Omega_delta; every regressor
 * entry is in [0, 1]): g_m within reach of the g box (CTL_ERR_G_MIN_BOX), the largest |f_hat|
 * (CTL_ERR_F_HAT_OVERFLOW), the denominator of (18) and the correction (20)-(21)
 * (CTL_ERR_DEN_OVERFLOW), the largest |u_c| (CTL_ERR_UC_OVERFLOW), the switching term (19)
 * at it and u_c + u_sw (CTL_ERR_SWITCH_OVERFLOW), and, with adapt, the rates of (17)
 * (CTL_ERR_RATE_OVERFLOW). The bounds are worst cases (the denominator at its least, g_m),
 * so a set close to single-precision overflow may be refused though no step of it would
 * overflow. An XCP retune runs this check in the control tick: no loop in it is longer than
 * CTL_MAX_THETA (or CTL_MAX_NEURONS * CTL_MAX_ORDER for the widths).
 * @param where  out, may be NULL: the field at fault
 * @return CTL_OK or the first CTL_ERR_* found
 */
ctl_status_t ctl_validate_at(const ctl_params_t *p, ctl_where_t *where);

/** ctl_validate_at() without the location. */
ctl_status_t ctl_validate(const ctl_params_t *p);

/**
 * Validate p and initialise c: estimates to theta0, command to u_safe, counters to zero.
 * On error c is left as it was. Not for interrupt context (copies the parameters).
 */
ctl_status_t ctl_init(ctl_t *c, const ctl_params_t *p);

/**
 * One control period.
 * @param t_us sample time in microseconds; must increase from step to step
 * @param x    measured state x1..xn (n = order)
 * @param yd   reference y_d and its derivatives y_d^(0)..y_d^(n), n + 1 values
 * @param out  out: the step's results (may not be NULL)
 * @return CTL_OK, or a CTL_REJECT_* code when the safe output was applied
 */
ctl_status_t ctl_step(ctl_t *c, uint64_t t_us, const float x[], const float yd[],
                      ctl_output_t *out);

/**
 * One period of the safe output, for a period without a usable sample (ctl_step calls it on
 * a rejected sample; the application on a stale fault): hold the last applied command for
 * safe_hold_periods periods, then move it towards u_safe by at most slew_per_s * ts_s; with
 * safe_jump, u_safe at once. The hold and the move stay within [u_min, u_max] when a retune
 * has narrowed it (see "Retuned limits" above). The command becomes the new last applied
 * one, so the next accepted step's slew limit starts from it. Safe from the control context
 * only.
 * @param flags  out, may be NULL: CTL_FLAG_SAFE; CTL_FLAG_JUMP when safe_jump moved the
 *               command to u_safe (not when it already was u_safe), or when a narrowed
 *               range moved it more than a slew step; CTL_FLAG_MAG_LIMIT when a narrowed
 *               range moved it
 * @return the command to apply, within [u_min, u_max]
 */
float ctl_safe_step(ctl_t *c, uint32_t *flags);

/**
 * One period that holds the last applied command without the safe output (the
 * application's ticks without a fresh sample before its stale fault, and while it waits for
 * the first sample): the command unchanged, or, after a retune narrowed [u_min, u_max]
 * under it, moved into the range (see "Retuned limits" above). It becomes the new last
 * applied command; the safe output's hold count is not touched. Safe from the control
 * context only.
 * @param flags  out, may be NULL: 0; CTL_FLAG_MAG_LIMIT when the range moved the command,
 *               with CTL_FLAG_JUMP when by more than a slew step
 * @return the command to apply, within [u_min, u_max]
 */
float ctl_hold(ctl_t *c, uint32_t *flags);

/** Number of f and g estimates, H + 1 each. */
unsigned ctl_theta_f_size(const ctl_t *c);
unsigned ctl_theta_g_size(const ctl_t *c);

/** A short English text of a status code ("ok", "s_lim must be > phi", ...); "unknown
 *  status" for a value that is none of them. Never NULL. */
const char *ctl_status_str(ctl_status_t status);

#endif /* CTL_H */
