/** @file json_strict.c @brief RFC 8259 lexical checks cJSON leaves out, see json_strict.h. */
#include "json_strict.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>

typedef struct {
    const unsigned char *s;
    size_t len;
    size_t pos;
    char *err;
    size_t errlen;
} scan_t;

static bool offence(const scan_t *sc, size_t at, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static bool offence(const scan_t *sc, size_t at, const char *fmt, ...)
{
    unsigned line = 1U;
    for (size_t i = 0U; (i < at) && (i < sc->len); i++) {
        line += (sc->s[i] == (unsigned char)'\n') ? 1U : 0U;
    }
    const int n = snprintf(sc->err, sc->errlen, "line %u: ", line);
    if ((n >= 0) && ((size_t)n < sc->errlen)) {
        va_list ap;
        va_start(ap, fmt);
        (void)vsnprintf(sc->err + n, sc->errlen - (size_t)n, fmt, ap);
        va_end(ap);
    }
    return false;
}

/* Length of the UTF-8 sequence at s[0..avail), or 0 when it is not well-formed. */
static size_t utf8_length(const unsigned char *s, size_t avail)
{
    const unsigned c = s[0];
    size_t n = 0U;
    uint32_t cp = 0U;
    uint32_t min = 0U;
    if (c < 0x80U) {
        return 1U;
    } else if ((c & 0xE0U) == 0xC0U) {
        n = 2U;
        cp = c & 0x1FU;
        min = 0x80U;
    } else if ((c & 0xF0U) == 0xE0U) {
        n = 3U;
        cp = c & 0x0FU;
        min = 0x800U;
    } else if ((c & 0xF8U) == 0xF0U) {
        n = 4U;
        cp = c & 0x07U;
        min = 0x10000U;
    } else {
        return 0U;
    }
    if (n > avail) {
        return 0U;
    }
    for (size_t i = 1U; i < n; i++) {
        if ((s[i] & 0xC0U) != 0x80U) {
            return 0U;
        }
        cp = (cp << 6U) | (s[i] & 0x3FU);
    }
    const bool surrogate = (cp >= 0xD800U) && (cp <= 0xDFFFU);
    return ((cp < min) || surrogate || (cp > 0x10FFFFU)) ? 0U : n;
}

static bool is_digit(unsigned char c)
{
    return (c >= (unsigned char)'0') && (c <= (unsigned char)'9');
}

static bool is_number_char(unsigned char c)
{
    return is_digit(c) || (c == (unsigned char)'-') || (c == (unsigned char)'+') ||
           (c == (unsigned char)'.') || (c == (unsigned char)'e') || (c == (unsigned char)'E');
}

/* The JSON number grammar over s[0..n). */
static bool number_ok(const unsigned char *s, size_t n)
{
    size_t i = 0U;
    if ((i < n) && (s[i] == (unsigned char)'-')) {
        i++;
    }
    if ((i < n) && (s[i] == (unsigned char)'0')) {
        i++;
    } else if ((i < n) && is_digit(s[i])) {
        while ((i < n) && is_digit(s[i])) {
            i++;
        }
    } else {
        return false;
    }
    if ((i < n) && (s[i] == (unsigned char)'.')) {
        i++;
        if (!((i < n) && is_digit(s[i]))) {
            return false;
        }
        while ((i < n) && is_digit(s[i])) {
            i++;
        }
    }
    if ((i < n) && ((s[i] == (unsigned char)'e') || (s[i] == (unsigned char)'E'))) {
        i++;
        if ((i < n) && ((s[i] == (unsigned char)'+') || (s[i] == (unsigned char)'-'))) {
            i++;
        }
        if (!((i < n) && is_digit(s[i]))) {
            return false;
        }
        while ((i < n) && is_digit(s[i])) {
            i++;
        }
    }
    return i == n;
}

static int hex_value(unsigned char c)
{
    int v = -1;
    if (is_digit(c)) {
        v = (int)c - (int)'0';
    } else if ((c >= (unsigned char)'a') && (c <= (unsigned char)'f')) {
        v = (int)c - (int)'a' + 10;
    } else if ((c >= (unsigned char)'A') && (c <= (unsigned char)'F')) {
        v = (int)c - (int)'A' + 10;
    } else {
        /* not a hex digit */
    }
    return v;
}

/* The 4 hex digits of a \u escape at s[at..], or -1. */
static long hex4(const scan_t *sc, size_t at)
{
    long v = 0;
    if ((at + 4U) > sc->len) {
        return -1;
    }
    for (size_t i = 0U; i < 4U; i++) {
        const int h = hex_value(sc->s[at + i]);
        if (h < 0) {
            return -1;
        }
        v = (v << 4) | (long)h;
    }
    return v;
}

/* A string from the opening quote at sc->pos; leaves pos after the closing quote. */
static bool scan_string(scan_t *sc)
{
    const size_t open = sc->pos;
    sc->pos++;
    while (sc->pos < sc->len) {
        const unsigned char c = sc->s[sc->pos];
        if (c == (unsigned char)'"') {
            sc->pos++;
            return true;
        }
        if (c < 0x20U) {
            return offence(sc, sc->pos, "raw control character 0x%02x in a string (write it "
                                        "as an escape)", (unsigned)c);
        }
        if (c != (unsigned char)'\\') {
            sc->pos++;
            continue;
        }
        if ((sc->pos + 1U) >= sc->len) {
            break;
        }
        const unsigned char e = sc->s[sc->pos + 1U];
        if (e != (unsigned char)'u') {
            const bool known = (e == (unsigned char)'"') || (e == (unsigned char)'\\') ||
                               (e == (unsigned char)'/') || (e == (unsigned char)'b') ||
                               (e == (unsigned char)'f') || (e == (unsigned char)'n') ||
                               (e == (unsigned char)'r') || (e == (unsigned char)'t');
            if (!known) {
                return offence(sc, sc->pos, "unknown escape \\%c in a string", (char)e);
            }
            sc->pos += 2U;
            continue;
        }
        const long cp = hex4(sc, sc->pos + 2U);
        if (cp < 0) {
            return offence(sc, sc->pos, "\\u must be followed by 4 hex digits");
        }
        if (cp == 0) {
            return offence(sc, sc->pos, "\\u0000 in a string (a NUL cannot be part of a name "
                                        "or value here)");
        }
        if ((cp >= 0xDC00L) && (cp <= 0xDFFFL)) {
            return offence(sc, sc->pos, "lone UTF-16 low surrogate \\u%04lx", cp);
        }
        if ((cp >= 0xD800L) && (cp <= 0xDBFFL)) {
            const size_t lo_at = sc->pos + 6U;
            const bool escape = ((lo_at + 1U) < sc->len) &&
                                (sc->s[lo_at] == (unsigned char)'\\') &&
                                (sc->s[lo_at + 1U] == (unsigned char)'u');
            const long lo = escape ? hex4(sc, lo_at + 2U) : -1L;
            if (!((lo >= 0xDC00L) && (lo <= 0xDFFFL))) {
                return offence(sc, sc->pos, "lone UTF-16 high surrogate \\u%04lx", cp);
            }
            sc->pos += 6U;
        }
        sc->pos += 6U;
    }
    return offence(sc, open, "string not closed");
}

bool json_strict_check(const char *text, size_t len, char *err, size_t errlen)
{
    scan_t sc = {(const unsigned char *)text, len, 0U, err, errlen};
    if ((len >= 3U) && (sc.s[0] == 0xEFU) && (sc.s[1] == 0xBBU) && (sc.s[2] == 0xBFU)) {
        return offence(&sc, 0U, "the file starts with a UTF-8 byte-order mark; save it as "
                                "UTF-8 without one");
    }
    for (size_t i = 0U; i < len;) {
        if (sc.s[i] == 0U) {
            return offence(&sc, i, "NUL byte (is this a text file?)");
        }
        const size_t n = utf8_length(&sc.s[i], len - i);
        if (n == 0U) {
            return offence(&sc, i, "byte 0x%02x is not valid UTF-8", (unsigned)sc.s[i]);
        }
        i += n;
    }
    unsigned depth = 0U;
    while (sc.pos < len) {
        const unsigned char c = sc.s[sc.pos];
        if ((c == (unsigned char)'[') || (c == (unsigned char)'{')) {
            depth++;
            if (depth > JSON_STRICT_MAX_DEPTH) {
                return offence(&sc, sc.pos, "nested deeper than %u arrays and objects",
                               JSON_STRICT_MAX_DEPTH);
            }
            sc.pos++;
        } else if ((c == (unsigned char)']') || (c == (unsigned char)'}')) {
            depth -= (depth > 0U) ? 1U : 0U; /* an unbalanced one is cJSON's syntax error */
            sc.pos++;
        } else if (c == (unsigned char)'"') {
            if (!scan_string(&sc)) {
                return false;
            }
        } else if ((c < 0x20U) && (c != (unsigned char)'\t') && (c != (unsigned char)'\n') &&
                   (c != (unsigned char)'\r')) {
            /* cJSON skips every byte up to 0x20 as white space; JSON allows only these four */
            return offence(&sc, sc.pos, "control character 0x%02x outside a string",
                           (unsigned)c);
        } else if ((c == (unsigned char)'-') || is_digit(c)) {
            const size_t start = sc.pos;
            while ((sc.pos < len) && is_number_char(sc.s[sc.pos])) {
                sc.pos++;
            }
            if (!number_ok(&sc.s[start], sc.pos - start)) {
                return offence(&sc, start, "'%.*s' is not a JSON number", (int)(sc.pos - start),
                               (const char *)&sc.s[start]);
            }
        } else {
            sc.pos++;
        }
    }
    return true;
}
