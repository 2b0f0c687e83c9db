/**
 * @file params_file.c
 * @brief PARAMS.json from a file, see params_json.h (params_load_file): a regular file only,
 *        at most PARAMS_FILE_LIMIT bytes, then params_from_json(). Host side only.
 */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L /* stat, open, fstat, fdopen */
#endif

#include "params_json.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* What a file that is not a regular one is, as host_sim/support/files.py says it. */
static const char *file_kind(mode_t mode)
{
    const char *kind = "not a regular file";
    if (S_ISDIR(mode)) {
        kind = "a directory";
    } else if (S_ISCHR(mode) || S_ISBLK(mode)) {
        kind = "a device";
    } else if (S_ISFIFO(mode)) {
        kind = "a FIFO";
    } else if (S_ISSOCK(mode)) {
        kind = "a socket";
    } else {
        /* a regular file, or a kind without a name here */
    }
    return kind;
}

/* A regular file of at most PARAMS_FILE_LIMIT bytes, or the message that says why not. */
static bool file_acceptable(const char *path, const struct stat *st, char *err, size_t errlen)
{
    if (!S_ISREG(st->st_mode)) {
        (void)snprintf(err, errlen, "%s: is %s, not a parameter file", path,
                       file_kind(st->st_mode));
        return false;
    }
    if (st->st_size > (off_t)PARAMS_FILE_LIMIT) {
        (void)snprintf(err, errlen, "%s: %lld bytes, more than a parameter file may have "
                       "(%u bytes)", path, (long long)st->st_size, PARAMS_FILE_LIMIT);
        return false;
    }
    return true;
}

/* Open a parameter file to read: stat() first, so that a device or a FIFO is refused before
 * it is opened at all; then open without waiting (a FIFO swapped in meanwhile opens at
 * once) and fstat() what was opened. NULL with the message on refusal. */
static FILE *open_params(const char *path, off_t *size, char *err, size_t errlen)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        if (errno == ENOENT) {
            (void)snprintf(err, errlen, "%s: cannot open (does the file exist?)", path);
        } else {
            (void)snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        }
        return NULL;
    }
    if (!file_acceptable(path, &st, err, errlen)) {
        return NULL;
    }
    const int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        (void)snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    if (fstat(fd, &st) != 0) {
        (void)snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        (void)close(fd);
        return NULL;
    }
    if (!file_acceptable(path, &st, err, errlen)) {
        (void)close(fd);
        return NULL;
    }
    FILE *f = fdopen(fd, "rb");
    if (f == NULL) {
        (void)snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        (void)close(fd);
        return NULL;
    }
    *size = st.st_size;
    return f;
}

/* Read what f holds, at most PARAMS_FILE_LIMIT bytes and a chunk, into a NUL-terminated
 * buffer sized from the size fstat() saw. Returns the buffer (NULL: out of memory) with its
 * length; *too_big when the file grew past the limit since. */
static char *read_bounded(FILE *f, off_t size, size_t *len, bool *too_big)
{
    const size_t most = (size_t)PARAMS_FILE_LIMIT + 4096U + 1U;
    size_t cap = (size_t)size + 4096U + 1U;
    char *buf = malloc(cap);
    *len = 0U;
    *too_big = false;
    if (buf == NULL) {
        return NULL;
    }
    for (;;) {
        if ((*len + 4096U + 1U) > cap) { /* a file that grew since fstat(): up to most */
            cap = ((cap * 2U) < most) ? (cap * 2U) : most;
            char *nb = realloc(buf, cap);
            if (nb == NULL) {
                free(buf);
                return NULL;
            }
            buf = nb;
        }
        const size_t got = fread(buf + *len, 1U, 4096U, f);
        *len += got;
        if (*len > (size_t)PARAMS_FILE_LIMIT) {
            *too_big = true;
            break;
        }
        if (got < 4096U) {
            break;
        }
    }
    buf[*len] = '\0';
    return buf;
}

bool params_load_file(const char *path, app_config_t *cfg, char *err, size_t errlen)
{
    char inner[256];
    off_t size = 0;
    size_t len = 0U;
    bool too_big = false;
    FILE *f = open_params(path, &size, err, errlen);
    if (f == NULL) {
        return false;
    }
    char *buf = read_bounded(f, size, &len, &too_big);
    const bool read_error = ferror(f) != 0;
    (void)fclose(f);
    if (buf == NULL) {
        (void)snprintf(err, errlen, "%s: out of memory", path);
        return false;
    }
    if (too_big || read_error) {
        free(buf);
        if (too_big) {
            (void)snprintf(err, errlen, "%s: more than a parameter file may have (%u bytes)",
                           path, PARAMS_FILE_LIMIT);
        } else {
            (void)snprintf(err, errlen, "%s: read error", path);
        }
        return false;
    }
    const bool ok = params_from_json(buf, len, cfg, inner, sizeof inner);
    free(buf);
    if (!ok) {
        (void)snprintf(err, errlen, "%s: %s", path, inner);
    }
    return ok;
}
