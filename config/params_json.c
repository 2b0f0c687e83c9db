/** @file params_json.c @brief PARAMS.json loader, see params_json.h. */
#include "params_json.h"

#include "json_strict.h"

#include <cjson/cJSON.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PARAMS_FORMAT "rbfctl-params/1"

typedef struct {
    char *err;
    size_t errlen;
    bool failed;
} errctx_t;

static void fail(errctx_t *ec, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void fail(errctx_t *ec, const char *fmt, ...)
{
    if (!ec->failed) {
        va_list ap;
        va_start(ap, fmt);
        (void)vsnprintf(ec->err, ec->errlen, fmt, ap);
        va_end(ap);
        ec->failed = true;
    }
}

static bool check_keys(errctx_t *ec, const cJSON *obj, const char *where,
                       const char *const allowed[], size_t n_allowed)
{
    for (const cJSON *it = obj->child; it != NULL; it = it->next) {
        bool known = false;
        for (size_t i = 0U; i < n_allowed; i++) {
            known = known || (strcmp(it->string, allowed[i]) == 0);
        }
        if (!known) {
            fail(ec, "%s%s: unknown field (misspelt?)", where, it->string);
            return false;
        }
    }
    return true;
}

static bool to_float(errctx_t *ec, const cJSON *item, const char *name, float *out)
{
    if (!cJSON_IsNumber(item)) {
        fail(ec, "%s: expected a number", name);
        return false;
    }
    const double v = item->valuedouble;
    if (!isfinite(v) || (fabs(v) > (double)FLT_MAX)) {
        fail(ec, "%s: %g is not a finite single-precision number", name, v);
        return false;
    }
    *out = (float)v;
    return true;
}

static const cJSON *require(errctx_t *ec, const cJSON *obj, const char *where, const char *key)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL) {
        fail(ec, "%s%s: missing field", where, key);
    }
    return item;
}

static bool get_float(errctx_t *ec, const cJSON *obj, const char *where, const char *key,
                      float *out)
{
    char name[96];
    const cJSON *item = require(ec, obj, where, key);
    (void)snprintf(name, sizeof name, "%s%s", where, key);
    return (item != NULL) && to_float(ec, item, name, out);
}

static bool get_bool(errctx_t *ec, const cJSON *obj, const char *key, bool *out)
{
    const cJSON *item = require(ec, obj, "", key);
    if ((item != NULL) && !cJSON_IsBool(item)) {
        fail(ec, "%s: expected true or false", key);
        return false;
    }
    if (item != NULL) {
        *out = cJSON_IsTrue(item) != 0;
    }
    return item != NULL;
}

/* A number, or an array of exactly `count` numbers when allow_scalar says a number may stand
 * for all of them. */
static bool get_vector(errctx_t *ec, const cJSON *obj, const char *where, const char *key,
                       float out[], unsigned count, bool allow_scalar)
{
    char name[96];
    const cJSON *item = require(ec, obj, where, key);
    if (item == NULL) {
        return false;
    }
    if (allow_scalar && cJSON_IsNumber(item)) {
        float v = 0.0f;
        (void)snprintf(name, sizeof name, "%s%s", where, key);
        if (!to_float(ec, item, name, &v)) {
            return false;
        }
        for (unsigned i = 0U; i < count; i++) {
            out[i] = v;
        }
        return true;
    }
    if (!cJSON_IsArray(item) || ((unsigned)cJSON_GetArraySize(item) != count)) {
        fail(ec, "%s%s: expected an array of %u numbers%s", where, key, count,
             allow_scalar ? " (or one number)" : "");
        return false;
    }
    unsigned i = 0U;
    for (const cJSON *el = item->child; el != NULL; el = el->next, i++) {
        (void)snprintf(name, sizeof name, "%s%s[%u]", where, key, i);
        if (!to_float(ec, el, name, &out[i])) {
            return false;
        }
    }
    return true;
}

/* H rows of n numbers; for sigma a row may also be one number (isotropic width). */
static bool get_matrix(errctx_t *ec, const cJSON *item, const char *name, unsigned rows,
                       unsigned cols, float out[][CTL_MAX_ORDER], bool allow_scalar_row)
{
    char el_name[96];
    unsigned i = 0U;
    for (const cJSON *row = item->child; row != NULL; row = row->next, i++) {
        (void)snprintf(el_name, sizeof el_name, "%s[%u]", name, i);
        if (allow_scalar_row && cJSON_IsNumber(row)) {
            float v = 0.0f;
            if (!to_float(ec, row, el_name, &v)) {
                return false;
            }
            for (unsigned j = 0U; j < cols; j++) {
                out[i][j] = v;
            }
            continue;
        }
        if (!cJSON_IsArray(row) || ((unsigned)cJSON_GetArraySize(row) != cols)) {
            fail(ec, "%s: expected an array of %u numbers (one per state)", el_name, cols);
            return false;
        }
        unsigned j = 0U;
        for (const cJSON *el = row->child; el != NULL; el = el->next, j++) {
            (void)snprintf(el_name, sizeof el_name, "%s[%u][%u]", name, i, j);
            if (!to_float(ec, el, el_name, &out[i][j])) {
                return false;
            }
        }
    }
    (void)rows;
    return true;
}

static bool parse_net(errctx_t *ec, const cJSON *root, const char *key, unsigned order,
                      ctl_net_params_t *np)
{
    static const char *const allowed[] = {"centres", "sigma", "theta0", "lower",
                                          "upper",   "gamma", "delta",  "comment"};
    char where[16];
    char name[32];
    const cJSON *net = require(ec, root, "", key);
    if (net == NULL) {
        return false;
    }
    (void)snprintf(where, sizeof where, "%s.", key);
    if (!cJSON_IsObject(net)) {
        fail(ec, "%s: expected an object", key);
        return false;
    }
    if (!check_keys(ec, net, where, allowed, sizeof allowed / sizeof allowed[0])) {
        return false;
    }
    const cJSON *centres = require(ec, net, where, "centres");
    if (centres == NULL) {
        return false;
    }
    if (!cJSON_IsArray(centres)) {
        fail(ec, "%scentres: expected an array of centres (may be empty)", where);
        return false;
    }
    const int h = cJSON_GetArraySize(centres);
    if (h > CTL_MAX_NEURONS) {
        fail(ec, "%scentres: %d neurons, more than CTL_MAX_NEURONS = %d (rebuild with a larger "
                 "-DCTL_MAX_NEURONS)", where, h, CTL_MAX_NEURONS);
        return false;
    }
    np->n_neurons = (uint8_t)h;
    const unsigned hu = (unsigned)h;
    (void)snprintf(name, sizeof name, "%scentres", where);
    if (!get_matrix(ec, centres, name, hu, order, np->centre, false)) {
        return false;
    }
    const cJSON *sigma = require(ec, net, where, "sigma");
    if (sigma == NULL) {
        return false;
    }
    (void)snprintf(name, sizeof name, "%ssigma", where);
    if (!cJSON_IsArray(sigma) || ((unsigned)cJSON_GetArraySize(sigma) != hu)) {
        fail(ec, "%s: expected an array of %u widths (one per centre)", name, hu);
        return false;
    }
    if (!get_matrix(ec, sigma, name, hu, order, np->sigma, true)) {
        return false;
    }
    return get_vector(ec, net, where, "theta0", np->theta0, hu + 1U, false) &&
           get_vector(ec, net, where, "lower", np->lower, hu + 1U, false) &&
           get_vector(ec, net, where, "upper", np->upper, hu + 1U, false) &&
           get_vector(ec, net, where, "gamma", np->gamma, hu + 1U, true) &&
           get_float(ec, net, where, "delta", &np->delta);
}

/* An optional whole number in [lo, 65535] under where (a table name with its dot). */
static bool get_count(errctx_t *ec, const cJSON *obj, const char *where, const char *key,
                      uint16_t lo, uint16_t dflt, uint16_t *out)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    *out = dflt;
    if (item == NULL) {
        return true;
    }
    if (!cJSON_IsNumber(item) || (item->valuedouble < (double)lo) ||
        (item->valuedouble > 65535.0) || ((item->valuedouble - floor(item->valuedouble)) > 0.0)) {
        fail(ec, "%s%s: expected a whole number from %u to 65535", where, key, (unsigned)lo);
        return false;
    }
    *out = (uint16_t)item->valueint;
    return true;
}

static bool parse_actuator(errctx_t *ec, const cJSON *root, ctl_params_t *p)
{
    static const char *const allowed[] = {"u_min",      "u_max",     "slew_per_s",
                                          "antiwindup", "input_sign", "safe_hold_periods",
                                          "safe_jump",  "comment"};
    const cJSON *act = require(ec, root, "", "actuator");
    if (act == NULL) {
        return false;
    }
    if (!cJSON_IsObject(act)) {
        fail(ec, "actuator: expected an object");
        return false;
    }
    if (!check_keys(ec, act, "actuator.", allowed, sizeof allowed / sizeof allowed[0]) ||
        !get_float(ec, act, "actuator.", "u_max", &p->u_max) ||
        !get_float(ec, act, "actuator.", "slew_per_s", &p->slew_per_s)) {
        return false;
    }
    p->input_sign = 1.0f; /* absent: g > 0 */
    if ((cJSON_GetObjectItemCaseSensitive(act, "input_sign") != NULL) &&
        !get_float(ec, act, "actuator.", "input_sign", &p->input_sign)) {
        return false;
    }
    p->u_min = -p->u_max; /* absent: the symmetric range */
    if ((cJSON_GetObjectItemCaseSensitive(act, "u_min") != NULL) &&
        !get_float(ec, act, "actuator.", "u_min", &p->u_min)) {
        return false;
    }
    const cJSON *jump = cJSON_GetObjectItemCaseSensitive(act, "safe_jump");
    p->safe_jump = false;
    if (jump != NULL) {
        if (!cJSON_IsBool(jump)) {
            fail(ec, "actuator.safe_jump: expected true or false");
            return false;
        }
        p->safe_jump = cJSON_IsTrue(jump) != 0;
    }
    if (!get_count(ec, act, "actuator.", "safe_hold_periods", 0U, 0U, &p->safe_hold_periods)) {
        return false;
    }
    const cJSON *aw = cJSON_GetObjectItemCaseSensitive(act, "antiwindup");
    p->antiwindup = CTL_ANTIWINDUP_FREEZE;
    if (aw != NULL) {
        if (cJSON_IsString(aw) && (strcmp(aw->valuestring, "freeze") == 0)) {
            p->antiwindup = CTL_ANTIWINDUP_FREEZE;
        } else if (cJSON_IsString(aw) && (strcmp(aw->valuestring, "none") == 0)) {
            p->antiwindup = CTL_ANTIWINDUP_NONE;
        } else if (cJSON_IsString(aw) && (strcmp(aw->valuestring, "uc") == 0)) {
            p->antiwindup = CTL_ANTIWINDUP_UC;
        } else {
            fail(ec, "actuator.antiwindup: expected \"freeze\", \"uc\" or \"none\"");
            return false;
        }
    }
    return true;
}

/* Required "reference": {"amplitude": [..], "omega_rad_s": [..], "phase_rad": [..], "offset"}:
 * a file without one would make the firmware track y_d = 0 without saying so. */
static bool parse_reference(errctx_t *ec, const cJSON *root, reference_t *r)
{
    static const char *const allowed[] = {"amplitude", "omega_rad_s", "phase_rad", "offset",
                                          "comment"};
    const cJSON *ref = cJSON_GetObjectItemCaseSensitive(root, "reference");
    memset(r, 0, sizeof *r);
    if (ref == NULL) {
        fail(ec, "reference: missing field (the trajectory y_d the controller tracks; write "
                 "{\"amplitude\": [], \"omega_rad_s\": [], \"phase_rad\": [], \"offset\": 0} "
                 "for a constant set point)");
        return false;
    }
    if (!cJSON_IsObject(ref)) {
        fail(ec, "reference: expected an object");
        return false;
    }
    if (!check_keys(ec, ref, "reference.", allowed, sizeof allowed / sizeof allowed[0])) {
        return false;
    }
    const cJSON *amp = cJSON_GetObjectItemCaseSensitive(ref, "amplitude");
    int n = 0;
    if (amp == NULL) {
        fail(ec, "reference.amplitude: missing field ([] for no sine)");
        return false;
    }
    {
        if (!cJSON_IsArray(amp) || (cJSON_GetArraySize(amp) > REF_MAX_SINES)) {
            fail(ec, "reference.amplitude: expected an array of at most %d numbers", REF_MAX_SINES);
            return false;
        }
        n = cJSON_GetArraySize(amp);
    }
    r->n_sines = (uint8_t)n;
    const unsigned nu = (unsigned)n;
    if ((nu > 0U) && (!get_vector(ec, ref, "reference.", "amplitude", r->amplitude, nu, false) ||
                      !get_vector(ec, ref, "reference.", "omega_rad_s", r->omega_rad_s, nu, false) ||
                      !get_vector(ec, ref, "reference.", "phase_rad", r->phase_rad, nu, false))) {
        return false;
    }
    if ((nu == 0U) && (!get_vector(ec, ref, "reference.", "omega_rad_s", r->omega_rad_s, 0U, false) ||
                       !get_vector(ec, ref, "reference.", "phase_rad", r->phase_rad, 0U, false))) {
        return false;
    }
    return (cJSON_GetObjectItemCaseSensitive(ref, "offset") == NULL) ||
           get_float(ec, ref, "reference.", "offset", &r->offset);
}


/* Optional "app": {"stale_periods": N, "telemetry_divider": N} */
static bool parse_app(errctx_t *ec, const cJSON *root, app_config_t *cfg)
{
    static const char *const allowed[] = {"stale_periods", "telemetry_divider", "comment"};
    const cJSON *app = cJSON_GetObjectItemCaseSensitive(root, "app");
    cfg->stale_periods = 5U;
    cfg->telemetry_divider = 10U;
    if (app == NULL) {
        return true;
    }
    if (!cJSON_IsObject(app)) {
        fail(ec, "app: expected an object");
        return false;
    }
    return check_keys(ec, app, "app.", allowed, sizeof allowed / sizeof allowed[0]) &&
           get_count(ec, app, "app.", "stale_periods", 1U, 5U, &cfg->stale_periods) &&
           get_count(ec, app, "app.", "telemetry_divider", 1U, 10U, &cfg->telemetry_divider);
}

/* Optional "switching_mode": "discrete" (default) or "paper". */
static bool get_switching_mode(errctx_t *ec, const cJSON *root, ctl_switching_mode_t *out)
{
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(root, "switching_mode");
    *out = CTL_SWITCHING_DISCRETE;
    if (m == NULL) {
        return true;
    }
    if (cJSON_IsString(m) && (strcmp(m->valuestring, "discrete") == 0)) {
        return true;
    }
    if (cJSON_IsString(m) && (strcmp(m->valuestring, "paper") == 0)) {
        *out = CTL_SWITCHING_PAPER;
        return true;
    }
    fail(ec, "switching_mode: expected \"discrete\" or \"paper\"");
    return false;
}

static bool parse_root(errctx_t *ec, const cJSON *root, ctl_params_t *p)
{
    static const char *const allowed[] = {
        "format", "order", "ts_s", "lambda", "k_s", "phi", "s_lim", "g_m", "d", "d_f", "d_g",
        "adapt", "switching", "switching_mode", "u_safe", "actuator", "f", "g", "reference",
        "app", "comment", "meta"};
    if (!cJSON_IsObject(root)) {
        fail(ec, "top level: expected a JSON object");
        return false;
    }
    if (!check_keys(ec, root, "", allowed, sizeof allowed / sizeof allowed[0])) {
        return false;
    }
    const cJSON *fmt = require(ec, root, "", "format");
    if ((fmt == NULL) || !cJSON_IsString(fmt) || (strcmp(fmt->valuestring, PARAMS_FORMAT) != 0)) {
        fail(ec, "format: expected \"%s\"", PARAMS_FORMAT);
        return false;
    }
    const cJSON *order = require(ec, root, "", "order");
    if (order == NULL) {
        return false;
    }
    if (!cJSON_IsNumber(order) || (order->valuedouble < 1.0) ||
        (order->valuedouble > (double)CTL_MAX_ORDER) ||
        ((order->valuedouble - floor(order->valuedouble)) > 0.0)) {
        fail(ec, "order: expected a whole number from 1 to CTL_MAX_ORDER = %d", CTL_MAX_ORDER);
        return false;
    }
    p->order = (uint8_t)order->valueint;
    const unsigned n = p->order;
    return get_float(ec, root, "", "ts_s", &p->ts_s) &&
           get_float(ec, root, "", "lambda", &p->lambda) &&
           get_float(ec, root, "", "k_s", &p->k_s) && get_float(ec, root, "", "phi", &p->phi) &&
           get_float(ec, root, "", "s_lim", &p->s_lim) &&
           get_float(ec, root, "", "g_m", &p->g_m) && get_float(ec, root, "", "d", &p->d) &&
           get_float(ec, root, "", "d_f", &p->d_f) && get_float(ec, root, "", "d_g", &p->d_g) &&
           get_bool(ec, root, "adapt", &p->adapt) &&
           get_bool(ec, root, "switching", &p->switching) &&
           get_switching_mode(ec, root, &p->switching_mode) &&
           get_float(ec, root, "", "u_safe", &p->u_safe) && parse_actuator(ec, root, p) &&
           parse_net(ec, root, "f", n, &p->f) && parse_net(ec, root, "g", n, &p->g);
}

void params_format_where(const ctl_where_t *w, char *out, size_t len)
{
    int n = (w->net != 0) ? snprintf(out, len, "%c.%s", w->net, w->field)
                          : snprintf(out, len, "%s", w->field);
    if ((w->index >= 0) && (n >= 0) && ((size_t)n < len)) {
        n += snprintf(out + n, len - (size_t)n, "[%d]", w->index);
    }
    if ((w->col >= 0) && (n >= 0) && ((size_t)n < len)) {
        (void)snprintf(out + n, len - (size_t)n, "[%d]", w->col);
    }
}

/* A key that appears twice in one object (cJSON would keep the first, Python the last). */
static bool no_duplicate_keys(errctx_t *ec, const cJSON *node, const char *where)
{
    for (const cJSON *a = node->child; a != NULL; a = a->next) {
        if (cJSON_IsObject(node)) {
            for (const cJSON *b = a->next; b != NULL; b = b->next) {
                if (strcmp(a->string, b->string) == 0) {
                    fail(ec, "%s%s: duplicate key (each key may appear once)", where, a->string);
                    return false;
                }
            }
        }
        char inner[64];
        if (cJSON_IsObject(node)) {
            (void)snprintf(inner, sizeof inner, "%s%s.", where, a->string);
        } else {
            (void)snprintf(inner, sizeof inner, "%s", where);
        }
        if (((a->child != NULL)) && !no_duplicate_keys(ec, a, inner)) {
            return false;
        }
    }
    return true;
}

bool params_from_json(const char *text, size_t len, app_config_t *cfg, char *err, size_t errlen)
{
    errctx_t ec = {err, errlen, false};
    app_config_t tmp;
    char lexical[160];
    memset(&tmp, 0, sizeof tmp);
    if (!json_strict_check(text, len, lexical, sizeof lexical)) {
        fail(&ec, "not valid JSON: %s", lexical);
        return false;
    }
    const char *parse_end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &parse_end, 0);
    if (root != NULL) { /* nothing but white space may follow the value */
        size_t at = (size_t)(parse_end - text);
        while ((at < len) && ((text[at] == ' ') || (text[at] == '\t') || (text[at] == '\n') ||
                              (text[at] == '\r'))) {
            at++;
        }
        if (at < len) {
            cJSON_Delete(root);
            root = NULL;
        }
    }
    if (root == NULL) {
        const char *at = (parse_end != NULL) ? parse_end : cJSON_GetErrorPtr();
        unsigned line = 1U;
        for (const char *c = text; (at != NULL) && (c < at) && (*c != '\0'); c++) {
            line += (*c == '\n') ? 1U : 0U;
        }
        fail(&ec, "not valid JSON (near line %u)", line);
        return false;
    }
    const bool ok = no_duplicate_keys(&ec, root, "") && parse_root(&ec, root, &tmp.ctl) &&
                    parse_reference(&ec, root, &tmp.ref) && parse_app(&ec, root, &tmp);
    cJSON_Delete(root);
    if (ok) {
        ctl_where_t where;
        const ctl_status_t st = ctl_validate_at(&tmp.ctl, &where);
        if (st != CTL_OK) {
            char field[64];
            params_format_where(&where, field, sizeof field);
            fail(&ec, "%s: %s (ctl_validate code %d)", field, ctl_status_str(st), (int)st);
            return false;
        }
        if (!reference_valid(&tmp.ref, tmp.ctl.order)) {
            fail(&ec, "reference: %s (code %d)", ctl_status_str(CTL_ERR_REFERENCE),
                 (int)CTL_ERR_REFERENCE);
            return false;
        }
        *cfg = tmp;
    }
    return ok;
}
