/**
 * @file json_strict.h
 * @brief The lexical rules of RFC 8259 that cJSON does not enforce, checked before cJSON
 *        parses a file, so that the C loader and Python's json module accept the same texts.
 *
 * Host-side (config/, under the Linux HAL and the host tools), not firmware. Rejected, with
 * the line of the first offence:
 * - a UTF-8 byte-order mark at the start;
 * - a NUL byte anywhere (cJSON would stop reading there);
 * - bytes that are not UTF-8 (overlong forms, surrogates and values above U+10FFFF too);
 * - a control character outside a string other than tab, line feed and carriage return
 *   (cJSON treats every byte up to 0x20 as white space);
 * - arrays and objects nested deeper than JSON_STRICT_MAX_DEPTH;
 * - a number outside the JSON grammar -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?,
 *   for example 010, 1., .5, +1, 0x10 (cJSON reads them with strtod);
 * - inside a string: a raw control character below U+0020, an unknown escape, the escape
 *   \u0000 (a C string would end there: "order\u0000x" would read as "order"), or a UTF-16
 *   surrogate escape that is not a well-formed pair.
 * Structure (brackets, commas, literals) is left to cJSON; duplicate keys are checked on the
 * parsed tree (params_json.c).
 */
#ifndef JSON_STRICT_H
#define JSON_STRICT_H

#include <stdbool.h>
#include <stddef.h>

/** Deepest nesting of arrays and objects accepted (PARAMS.json needs 3; Python's json module
 *  and cJSON would otherwise stop at different depths near 1000). */
#define JSON_STRICT_MAX_DEPTH 64U

/**
 * Check len bytes of text. On an offence returns false and writes "line N: what" to err.
 */
bool json_strict_check(const char *text, size_t len, char *err, size_t errlen);

#endif /* JSON_STRICT_H */
