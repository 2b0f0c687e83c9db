/**
 * @file canshim.c
 * @brief A socket-level stand-in for SocketCAN raw sockets, for timing on kernels without
 *        CAN (LD_PRELOAD). NOT CAN: an instrument for measuring the real-time loop natively.
 *
 * socket(PF_CAN, SOCK_RAW, CAN_RAW) returns an AF_UNIX datagram socket instead. bind()
 * autobinds it and registers it with the hub (tools/canshim/canshim_hub.c), which forwards
 * every 16-byte struct can_frame a member sends to all the other members, as a CAN bus
 * delivers a frame to every other socket on the interface. The socket's CAN_RAW_FILTER list
 * is applied on receipt, as the kernel does; SIOCGIFINDEX and SIOCGIFFLAGS answer for any
 * interface name (index 1, up). The bus is named by CANSHIM_BUS (see canshim.h): processes
 * with the same name, in the same network namespace, are on one bus; tools/with-bus gives
 * each invocation a private name unless told to join one. On bind() the socket says hello to
 * the hub and connects to the socket the hub answers from (one per member, so that the
 * kernel's 10-datagram queue limit does not apply; see canshim_hub.c).
 * read, recv, recvfrom, recvmsg, write, send, sendto and sendmsg are redirected for these
 * sockets only; every other socket goes to libc untouched.
 */
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "canshim.h"

#define MAX_FD 1024
#define MAX_FILTERS CANSHIM_MAX_FILTERS

typedef struct {
    int active;
    int joined; /* connected to its hub socket */
    int have_filters;
    unsigned n_filters;
    struct can_filter filters[MAX_FILTERS];
} shim_sock_t;

static shim_sock_t socks[MAX_FD];

#define REAL(name, ret, ...)                                                                  \
    static ret (*real_##name)(__VA_ARGS__);                                                   \
    static void load_##name(void)                                                             \
    {                                                                                         \
        if (real_##name == NULL) {                                                            \
            void *sym = dlsym(RTLD_NEXT, #name); /* memcpy: ISO C has no such cast */        \
            memcpy(&real_##name, &sym, sizeof sym);                                           \
        }                                                                                     \
    }

REAL(socket, int, int, int, int)
REAL(bind, int, int, const struct sockaddr *, socklen_t)
REAL(setsockopt, int, int, int, int, const void *, socklen_t)
REAL(close, int, int)
REAL(read, ssize_t, int, void *, size_t)
REAL(write, ssize_t, int, const void *, size_t)
REAL(recv, ssize_t, int, void *, size_t, int)
REAL(recvfrom, ssize_t, int, void *, size_t, int, struct sockaddr *, socklen_t *)
REAL(recvmsg, ssize_t, int, struct msghdr *, int)
REAL(send, ssize_t, int, const void *, size_t, int)
REAL(sendto, ssize_t, int, const void *, size_t, int, const struct sockaddr *, socklen_t)
REAL(sendmsg, ssize_t, int, const struct msghdr *, int)
REAL(ioctl, int, int, unsigned long, void *)

static int is_shim(int fd)
{
    return (fd >= 0) && (fd < MAX_FD) && socks[fd].active;
}

/* The hub's address for CANSHIM_BUS; 0 (and a note on stderr) when the name is unusable. */
static socklen_t hub_address(struct sockaddr_un *a)
{
    const char *bus = getenv("CANSHIM_BUS");
    if ((bus != NULL) && (bus[0] != '\0') && !canshim_bus_ok(bus)) {
        fprintf(stderr, "canshim: CANSHIM_BUS='%s' is not a bus name (1 to %u of A-Z a-z 0-9 "
                ". _ -)\n", bus, CANSHIM_BUS_MAX);
        return 0;
    }
    return canshim_hub_address(a, bus);
}

/* Join the bus: hello to the hub, its answer names the socket this one connects to. Done
 * blocking (with a deadline) whatever the socket's O_NONBLOCK; 0 or -1. */
#define JOIN_WAIT_MS 2000U

static int join_bus(int fd)
{
    struct sockaddr_un hub;
    const socklen_t hl = hub_address(&hub);
    if (hl == 0) {
        return -1;
    }
    const int flags = fcntl(fd, F_GETFL);
    if ((flags < 0) || (fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) < 0)) {
        return -1;
    }
    load_sendto();
    load_recvfrom();
    /* A hub started a moment ago may not be bound yet (a script that starts it and then
     * its members): wait for it up to JOIN_WAIT_MS before saying there is none. */
    ssize_t sent = real_sendto(fd, "H", 1U, 0, (struct sockaddr *)&hub, hl);
    for (unsigned waited = 0U; (sent != 1) && ((errno == ECONNREFUSED) || (errno == ENOENT)) &&
                               (waited < JOIN_WAIT_MS); waited += 20U) {
        const struct timespec step = {0, 20000000L};
        (void)nanosleep(&step, NULL);
        sent = real_sendto(fd, "H", 1U, 0, (struct sockaddr *)&hub, hl);
    }
    int ok = sent == 1;
    struct pollfd p = {fd, POLLIN, 0};
    ok = ok && (poll(&p, 1U, 5000) == 1);
    struct sockaddr_un from;
    socklen_t fl = sizeof from;
    char b = 0;
    ok = ok && (real_recvfrom(fd, &b, 1U, MSG_DONTWAIT, (struct sockaddr *)&from, &fl) == 1);
    ok = ok && (b == CANSHIM_ACK) && (connect(fd, (struct sockaddr *)&from, fl) == 0);
    (void)fcntl(fd, F_SETFL, flags);
    return ok ? 0 : -1;
}

/* Whether the socket's CAN_RAW_FILTER list lets the frame through (none set: all). */
static int passes(const shim_sock_t *s, const struct can_frame *f)
{
    return canshim_passes(s->filters, s->n_filters, s->have_filters, f->can_id);
}

/* The socket's filter list to its hub socket, which then forwards only what passes (as the
 * kernel filters before a socket's queue). */
static void send_filters(int fd)
{
    unsigned char m[1U + (MAX_FILTERS * sizeof(struct can_filter))];
    m[0] = (unsigned char)CANSHIM_FILTER;
    const size_t n = socks[fd].n_filters * sizeof(struct can_filter);
    memcpy(&m[1], socks[fd].filters, n);
    load_sendto();
    (void)real_sendto(fd, m, 1U + n, 0, NULL, 0);
}

int socket(int domain, int type, int protocol)
{
    load_socket();
    if ((domain == PF_CAN) && ((type & 0xF) == SOCK_RAW) && (protocol == CAN_RAW)) {
        const int fd = real_socket(AF_UNIX, SOCK_DGRAM | (type & (SOCK_NONBLOCK | SOCK_CLOEXEC)), 0);
        if ((fd >= 0) && (fd < MAX_FD)) {
            memset(&socks[fd], 0, sizeof socks[fd]);
            socks[fd].active = 1;
        }
        return fd;
    }
    return real_socket(domain, type, protocol);
}

int bind(int fd, const struct sockaddr *addr, socklen_t len)
{
    load_bind();
    if (!is_shim(fd)) {
        return real_bind(fd, addr, len);
    }
    struct sockaddr_un me;
    memset(&me, 0, sizeof me);
    me.sun_family = AF_UNIX;
    if (real_bind(fd, (struct sockaddr *)&me, sizeof(sa_family_t)) < 0) { /* autobind */
        return -1;
    }
    if (join_bus(fd) != 0) {
        errno = ENODEV; /* no hub: as if the interface did not exist */
        return -1;
    }
    socks[fd].joined = 1;
    if (socks[fd].have_filters) {
        send_filters(fd);
    }
    return 0;
}

int setsockopt(int fd, int level, int name, const void *val, socklen_t len)
{
    load_setsockopt();
    if (!is_shim(fd)) {
        return real_setsockopt(fd, level, name, val, len);
    }
    if (level == SOL_CAN_RAW) {
        if (name == CAN_RAW_FILTER) {
            const unsigned n = (unsigned)(len / sizeof(struct can_filter));
            if (n > MAX_FILTERS) {
                errno = EINVAL;
                return -1;
            }
            socks[fd].have_filters = 1;
            socks[fd].n_filters = n;
            if (n > 0U) {
                memcpy(socks[fd].filters, val, n * sizeof(struct can_filter));
            }
            if (socks[fd].joined) {
                send_filters(fd);
            }
        }
        return 0; /* error filter, own messages, FD frames: nothing to emulate */
    }
    const int r = real_setsockopt(fd, level, name, val, len);
    return (r < 0 && errno == ENOPROTOOPT) ? 0 : r;
}

int ioctl(int fd, unsigned long req, ...)
{
    va_list ap;
    va_start(ap, req);
    void *arg = va_arg(ap, void *);
    va_end(ap);
    load_ioctl();
    if (is_shim(fd) && ((req == SIOCGIFINDEX) || (req == SIOCGIFFLAGS))) {
        struct ifreq *ifr = (struct ifreq *)arg;
        if (req == SIOCGIFINDEX) {
            ifr->ifr_ifindex = 1;
        } else {
            ifr->ifr_flags = (short)(IFF_UP | IFF_RUNNING | IFF_NOARP);
        }
        return 0;
    }
    return real_ioctl(fd, req, arg);
}

int close(int fd)
{
    load_close();
    if (is_shim(fd)) {
        load_sendto();
        (void)real_sendto(fd, "B", 1U, MSG_DONTWAIT, NULL, 0); /* to its hub socket */
        socks[fd].active = 0;
    }
    return real_close(fd);
}

/* One frame for a member socket: datagrams the filters reject are dropped here. */
static ssize_t shim_recvmsg(int fd, struct msghdr *m, int flags)
{
    load_recvmsg();
    for (;;) {
        const ssize_t n = real_recvmsg(fd, m, flags);
        if (n < (ssize_t)sizeof(struct can_frame) || m->msg_iovlen == 0U ||
            m->msg_iov[0].iov_len < sizeof(struct can_frame)) {
            return n;
        }
        struct can_frame f;
        memcpy(&f, m->msg_iov[0].iov_base, sizeof f);
        if (passes(&socks[fd], &f)) {
            return n;
        }
    }
}

static ssize_t shim_recv(int fd, void *buf, size_t len, int flags)
{
    struct iovec v = {buf, len};
    struct msghdr m;
    memset(&m, 0, sizeof m);
    m.msg_iov = &v;
    m.msg_iovlen = 1U;
    return shim_recvmsg(fd, &m, flags);
}

/* A frame to the hub: the socket is connected to its own hub socket. */
static ssize_t shim_send(int fd, const void *buf, size_t len, int flags)
{
    load_sendto();
    return real_sendto(fd, buf, len, flags, NULL, 0);
}

ssize_t read(int fd, void *buf, size_t len)
{
    load_read();
    return is_shim(fd) ? shim_recv(fd, buf, len, 0) : real_read(fd, buf, len);
}

ssize_t recv(int fd, void *buf, size_t len, int flags)
{
    load_recv();
    return is_shim(fd) ? shim_recv(fd, buf, len, flags) : real_recv(fd, buf, len, flags);
}

ssize_t recvfrom(int fd, void *buf, size_t len, int flags, struct sockaddr *a, socklen_t *al)
{
    load_recvfrom();
    if (!is_shim(fd)) {
        return real_recvfrom(fd, buf, len, flags, a, al);
    }
    if (al != NULL) {
        *al = 0;
    }
    return shim_recv(fd, buf, len, flags);
}

ssize_t recvmsg(int fd, struct msghdr *m, int flags)
{
    load_recvmsg();
    if (!is_shim(fd)) {
        return real_recvmsg(fd, m, flags);
    }
    m->msg_name = NULL; /* the hub's address means nothing to a CAN socket */
    m->msg_namelen = 0;
    return shim_recvmsg(fd, m, flags);
}

ssize_t write(int fd, const void *buf, size_t len)
{
    load_write();
    return is_shim(fd) ? shim_send(fd, buf, len, 0) : real_write(fd, buf, len);
}

ssize_t send(int fd, const void *buf, size_t len, int flags)
{
    load_send();
    return is_shim(fd) ? shim_send(fd, buf, len, flags) : real_send(fd, buf, len, flags);
}

ssize_t sendto(int fd, const void *buf, size_t len, int flags, const struct sockaddr *a,
               socklen_t al)
{
    load_sendto();
    return is_shim(fd) ? shim_send(fd, buf, len, flags) : real_sendto(fd, buf, len, flags, a, al);
}

ssize_t sendmsg(int fd, const struct msghdr *m, int flags)
{
    load_sendmsg();
    if (!is_shim(fd)) {
        return real_sendmsg(fd, m, flags);
    }
    struct msghdr c = *m;
    c.msg_name = NULL; /* to its hub socket, which it is connected to */
    c.msg_namelen = 0;
    return real_sendmsg(fd, &c, flags);
}
