/**
 * @file canshim.h
 * @brief The stand-in CAN bus's hub address: an abstract AF_UNIX name per bus. The bus is
 *        named by CANSHIM_BUS (the hub also by --bus NAME): "\0rbfctl-canshim-hub/NAME";
 *        unset or empty, the unnamed bus "\0rbfctl-canshim-hub". Abstract names belong to a
 *        network namespace: buses of one name in two namespaces are two buses.
 */
#ifndef CANSHIM_H
#define CANSHIM_H

#include <linux/can.h>
#include <stddef.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <stdio.h>
#include <unistd.h>

#define CANSHIM_HUB "\0rbfctl-canshim-hub"
#define CANSHIM_BUS_MAX 64U /* the longest bus name */
#define CANSHIM_MAX_MEMBERS 64
#define CANSHIM_HELLO 'H' /* member -> hub's address: join */
#define CANSHIM_ACK 'A'   /* hub's socket for the member -> member: joined, talk to me */
#define CANSHIM_BYE 'B'   /* member -> its hub socket: leaving */
#define CANSHIM_FILTER 'F' /* member -> its hub socket: 'F' + its CAN_RAW_FILTER list */
#define CANSHIM_MAX_FILTERS 64U

/* Frames are 16 (CAN_MTU) or 72 bytes (CANFD_MTU) long, control messages an odd length. */

/** Whether a CAN_RAW_FILTER list (have == 0: none set, everything passes) lets id through,
 *  as the kernel's CAN_RAW decides it. */
static inline int canshim_passes(const struct can_filter *f, unsigned n, int have, canid_t id)
{
    if (!have) {
        return 1;
    }
    for (unsigned i = 0U; i < n; i++) {
        const int inv = (f[i].can_id & CAN_INV_FILTER) != 0U;
        const int hit = ((id & f[i].can_mask) == (f[i].can_id & ~CAN_INV_FILTER & f[i].can_mask));
        if (hit != inv) {
            return 1;
        }
    }
    return 0;
}

/** Whether name is a usable bus name: 1 to CANSHIM_BUS_MAX of [A-Za-z0-9._-]. */
static inline int canshim_bus_ok(const char *name)
{
    const size_t n = strlen(name);
    if ((n == 0U) || (n > CANSHIM_BUS_MAX)) {
        return 0;
    }
    for (size_t i = 0U; i < n; i++) {
        const char c = name[i];
        const int ok = ((c >= 'a') && (c <= 'z')) || ((c >= 'A') && (c <= 'Z')) ||
                       ((c >= '0') && (c <= '9')) || (c == '.') || (c == '_') || (c == '-');
        if (!ok) {
            return 0;
        }
    }
    return 1;
}

/** The hub's address for bus name (NULL or "": the unnamed bus); its length. The caller has
 *  checked name with canshim_bus_ok. A named bus is the user's own: its address holds the
 *  real user id, so that another user's `--bus demo` on this machine is another bus, never
 *  the same one joined silently. */
static inline socklen_t canshim_hub_address(struct sockaddr_un *a, const char *name)
{
    memset(a, 0, sizeof *a);
    a->sun_family = AF_UNIX;
    size_t n = sizeof CANSHIM_HUB - 1U; /* abstract: leading NUL, no trailing one */
    memcpy(a->sun_path, CANSHIM_HUB, n);
    if ((name != NULL) && (name[0] != '\0')) {
        char uid[16];
        const int u = snprintf(uid, sizeof uid, "/%u", (unsigned)getuid());
        if ((u > 0) && ((size_t)u < sizeof uid)) {
            memcpy(&a->sun_path[n], uid, (size_t)u);
            n += (size_t)u;
        }
        a->sun_path[n] = '/';
        n++;
        memcpy(&a->sun_path[n], name, strlen(name));
        n += strlen(name);
    }
    return (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n);
}

#endif /* CANSHIM_H */
