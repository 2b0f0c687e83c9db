/**
 * @file canshim_hub.c
 * @brief The hub of the stand-in CAN bus (see canshim.c): every datagram a member sends goes
 *        to all the other members. A socket-level stand-in, not CAN. Runs until
 *        SIGTERM/SIGINT; prints how many frames it forwarded and how many it dropped.
 *
 * A member says hello (one byte) to the bus's address; the hub answers from a socket of its
 * own for that member, connected to it, and the member connects back. Between two sockets
 * connected to each other the kernel does not apply net.unix.max_dgram_qlen (10 datagrams
 * by default), only the sender's send buffer; past that, the hub keeps a member's frames in
 * a ring of its own (CANSHIM_RING frames) and sends them when the member's socket takes them
 * again (poll for POLLOUT). A frame is dropped only when that ring is full, so a member that
 * reads a burst late loses nothing, and no sysctl is ever read or written.
 *
 * One CAN interface delivers frames in the one order they were sent, whichever socket sent
 * them. With a socket per member the hub would read them member by member, so each frame
 * carries the kernel's time of its send (SO_TIMESTAMPNS) and each round forwards, in that
 * order, every frame sent before the round began (later ones wait for the next round). A
 * member's CAN_RAW_FILTER list is applied here too, as the kernel applies it before a
 * socket's queue, so that a member which reads now and then (an XCP master) does not fill
 * its queue with frames it would throw away.
 *
 * It stops when the process that started it ends (PR_SET_PDEATHSIG).
 * Usage: canshim_hub [--bus NAME]; exit 0 when stopped, 2 on a bad command line, 3 when the
 * bus already has a hub (its address is in use), 1 on any other failure.
 */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "canshim.h"

#define CANSHIM_RING 8192U /* frames a member may be behind, beyond its socket's buffer */
#define FRAME_MAX 72U      /* struct canfd_frame */
#define HELD_MAX 8192U     /* frames read in one round */

typedef struct {
    int fd;
    unsigned id; /* unique while the hub runs */
    int dead;
    int behind; /* its ring was full at the last frame for it */
    int have_filters;
    unsigned n_filters;
    struct can_filter filters[CANSHIM_MAX_FILTERS];
    unsigned head;
    unsigned count;
    unsigned char (*frames)[FRAME_MAX];
    unsigned char *lens;
} member_t;

/* A frame read, not yet forwarded: its time of sending orders it. */
typedef struct {
    uint64_t ts;
    unsigned long seq; /* the order it was read in: ties */
    unsigned from;     /* its sender's id */
    unsigned char len;
    unsigned char data[FRAME_MAX];
} held_t;

typedef struct {
    member_t m[CANSHIM_MAX_MEMBERS];
    unsigned n;
    unsigned next_id;
    held_t held[HELD_MAX];
    unsigned n_held;
    unsigned long seq;
    unsigned long forwarded;
    unsigned long dropped;
} hub_t;

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static void usage(FILE *to)
{
    fprintf(to,
            "usage: canshim_hub [--bus NAME]\n"
            "The hub of the CAN-socket stand-in (tools/canshim): forwards every frame a member\n"
            "sends to all the other members of the bus. Members are processes run with\n"
            "LD_PRELOAD=build/host/canshim.so and the same CANSHIM_BUS. Normally started by\n"
            "tools/with-bus, not by hand.\n"
            "  --bus NAME  the bus (1 to 64 of A-Z a-z 0-9 . _ -); default: $CANSHIM_BUS, or\n"
            "              the unnamed bus when that is unset\n"
            "  --help      this text\n"
            "Stops on SIGTERM or SIGINT, or when the process that started it ends, and prints\n"
            "the frames forwarded and dropped. Exit 3: the bus already has a hub. It never\n"
            "changes a sysctl.\n");
}

/* Whether errno says the member's socket is gone. */
static int gone(int err)
{
    return (err == ECONNREFUSED) || (err == ENOTCONN) || (err == EPIPE) || (err == ECONNRESET);
}

static int would_block(int err)
{
    return (err == EAGAIN) || (err == EWOULDBLOCK) || (err == ENOBUFS);
}

/* Send member j's queued frames until its socket is full again. */
static void flush(hub_t *h, member_t *j)
{
    while ((j->count > 0U) && !j->dead) {
        const ssize_t r = send(j->fd, j->frames[j->head], j->lens[j->head], MSG_DONTWAIT);
        if ((r < 0) && would_block(errno)) {
            return;
        }
        if ((r < 0) && gone(errno)) {
            j->dead = 1;
            return;
        }
        if (r < 0) {
            h->dropped++;
        } else {
            h->forwarded++;
        }
        j->head = (j->head + 1U) % CANSHIM_RING;
        j->count--;
    }
}

/* One frame from the member of id `from` to every other member its filters let it through
 * to, in order behind what each has queued. */
static void forward(hub_t *h, unsigned from, const unsigned char *buf, size_t len)
{
    canid_t id;
    memcpy(&id, buf, sizeof id);
    for (unsigned i = 0U; i < h->n; i++) {
        member_t *j = &h->m[i];
        if ((j->id == from) || j->dead ||
            !canshim_passes(j->filters, j->n_filters, j->have_filters, id)) {
            continue;
        }
        if (j->count == 0U) {
            const ssize_t r = send(j->fd, buf, len, MSG_DONTWAIT);
            if (r == (ssize_t)len) {
                h->forwarded++;
                continue;
            }
            if ((r < 0) && gone(errno)) {
                j->dead = 1;
                continue;
            }
            if ((r >= 0) || !would_block(errno)) {
                h->dropped++;
                continue;
            }
        }
        if (j->count == CANSHIM_RING) {
            h->dropped++; /* the member is CANSHIM_RING frames behind */
            if (!j->behind) {
                j->behind = 1;
                fprintf(stderr, "canshim_hub: a member is %u frames behind: frames to it are "
                        "dropped until it reads\n", CANSHIM_RING);
            }
            continue;
        }
        if (j->count < (CANSHIM_RING / 2U)) {
            j->behind = 0; /* caught up: a next fall behind is said again, once */
        }
        const unsigned t = (j->head + j->count) % CANSHIM_RING;
        memcpy(j->frames[t], buf, len);
        j->lens[t] = (unsigned char)len;
        j->count++;
    }
}

/* A hello on the bus's address: a socket of the hub's own for the new member. */
static void join(hub_t *h, int fd)
{
    struct sockaddr_un from;
    socklen_t fl = sizeof from;
    unsigned char b = 0U;
    const ssize_t len = recvfrom(fd, &b, 1U, MSG_DONTWAIT, (struct sockaddr *)&from, &fl);
    if ((len != 1) || (b != (unsigned char)CANSHIM_HELLO)) {
        return;
    }
    if (h->n == CANSHIM_MAX_MEMBERS) {
        fprintf(stderr, "canshim_hub: %d members already: one more refused\n",
                CANSHIM_MAX_MEMBERS);
        return;
    }
    member_t *m = &h->m[h->n];
    memset(m, 0, sizeof *m);
    m->fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    struct sockaddr_un any;
    memset(&any, 0, sizeof any);
    any.sun_family = AF_UNIX;
    m->frames = malloc(CANSHIM_RING * sizeof *m->frames);
    m->lens = malloc(CANSHIM_RING);
    const int big = 1 << 20; /* as far as net.core.wmem_max lets it */
    const int on = 1;        /* before the member knows the socket: its every frame stamped */
    if ((m->fd < 0) || (m->frames == NULL) || (m->lens == NULL) ||
        (bind(m->fd, (struct sockaddr *)&any, sizeof(sa_family_t)) != 0) ||
        (connect(m->fd, (struct sockaddr *)&from, fl) != 0) ||
        (setsockopt(m->fd, SOL_SOCKET, SO_SNDBUF, &big, sizeof big) != 0) ||
        (setsockopt(m->fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) ||
        (send(m->fd, "A", 1U, MSG_DONTWAIT) != 1)) {
        perror("canshim_hub: a member's socket");
        if (m->fd >= 0) {
            (void)close(m->fd);
        }
        free(m->frames);
        free(m->lens);
        return;
    }
    m->id = h->next_id;
    h->next_id++;
    h->n++;
}

static uint64_t now_ns(void)
{
    struct timespec t;
    (void)clock_gettime(CLOCK_REALTIME, &t); /* the clock of SO_TIMESTAMPNS */
    return ((uint64_t)t.tv_sec * 1000000000ULL) + (uint64_t)t.tv_nsec;
}

/* A member's control message: its goodbye, or its filter list. */
static void control(member_t *m, const unsigned char *buf, size_t len)
{
    if ((len == 1U) && (buf[0] == (unsigned char)CANSHIM_BYE)) {
        m->dead = 1;
    } else if ((buf[0] == (unsigned char)CANSHIM_FILTER) &&
               ((len - 1U) / sizeof(struct can_filter) <= CANSHIM_MAX_FILTERS)) {
        m->have_filters = 1;
        m->n_filters = (unsigned)((len - 1U) / sizeof(struct can_filter));
        memcpy(m->filters, &buf[1], m->n_filters * sizeof(struct can_filter));
    }
}

/* What member i sent, read into the held frames until its queue is empty or it sent a frame
 * after `until` (that one is held too; the ones behind it are later still). */
static void gather(hub_t *h, unsigned i, uint64_t until)
{
    member_t *m = &h->m[i];
    while (!m->dead && (h->n_held < HELD_MAX)) {
        unsigned char buf[1U + (CANSHIM_MAX_FILTERS * sizeof(struct can_filter))];
        union {
            struct cmsghdr align;
            unsigned char space[CMSG_SPACE(sizeof(struct timespec))];
        } c;
        struct iovec v = {buf, sizeof buf};
        struct msghdr msg;
        memset(&msg, 0, sizeof msg);
        msg.msg_iov = &v;
        msg.msg_iovlen = 1U;
        msg.msg_control = c.space;
        msg.msg_controllen = sizeof c.space;
        const ssize_t len = recvmsg(m->fd, &msg, MSG_DONTWAIT);
        if ((len < 0) && would_block(errno)) {
            return;
        }
        if (len == 0) {
            continue; /* an empty datagram: not a frame, and no end (datagrams have none) */
        }
        if (len < 0) {
            m->dead = 1;
            return;
        }
        if (((size_t)len % 2U) == 1U) {
            control(m, buf, (size_t)len);
            continue;
        }
        if ((size_t)len > FRAME_MAX) {
            continue;
        }
        uint64_t ts = until;
        for (struct cmsghdr *k = CMSG_FIRSTHDR(&msg); k != NULL; k = CMSG_NXTHDR(&msg, k)) {
            if ((k->cmsg_level == SOL_SOCKET) && (k->cmsg_type == SCM_TIMESTAMPNS)) {
                struct timespec t;
                memcpy(&t, CMSG_DATA(k), sizeof t);
                ts = ((uint64_t)t.tv_sec * 1000000000ULL) + (uint64_t)t.tv_nsec;
            }
        }
        held_t *f = &h->held[h->n_held];
        h->n_held++;
        f->ts = ts;
        f->seq = h->seq;
        h->seq++;
        f->from = m->id;
        f->len = (unsigned char)len;
        memcpy(f->data, buf, (size_t)len);
        if (ts > until) {
            return;
        }
    }
}

static int by_time(const void *a, const void *b)
{
    const held_t *x = a;
    const held_t *y = b;
    if (x->ts != y->ts) {
        return (x->ts < y->ts) ? -1 : 1;
    }
    return (x->seq < y->seq) ? -1 : ((x->seq > y->seq) ? 1 : 0);
}

/* One round: every member's frames sent before it began, forwarded in the order they were
 * sent; a frame sent later waits (a clock step of over a second does not hold it). */
static void round_trip(hub_t *h)
{
    const uint64_t until = now_ns();
    /* the first member read changes every round: one that floods the held frames cannot
     * keep the others' frames waiting round after round */
    static unsigned first;
    for (unsigned k = 0U; k < h->n; k++) {
        gather(h, (first + k) % h->n, until);
    }
    first++;
    qsort(h->held, h->n_held, sizeof h->held[0], by_time);
    unsigned k = 0U;
    for (unsigned i = 0U; i < h->n_held; i++) {
        const held_t *f = &h->held[i];
        if ((f->ts <= until) || (f->ts > until + 1000000000ULL)) {
            forward(h, f->from, f->data, f->len);
        } else {
            h->held[k] = *f;
            k++;
        }
    }
    h->n_held = k;
}

/* The members that left or whose socket is gone. */
static void reap(hub_t *h)
{
    unsigned k = 0U;
    for (unsigned i = 0U; i < h->n; i++) {
        member_t *m = &h->m[i];
        if (m->dead) {
            (void)close(m->fd);
            free(m->frames);
            free(m->lens);
        } else {
            h->m[k] = *m;
            k++;
        }
    }
    h->n = k;
}

static int parse(int argc, char **argv, const char **bus)
{
    *bus = getenv("CANSHIM_BUS");
    for (int i = 1; i < argc; i++) {
        if ((strcmp(argv[i], "--help") == 0) || (strcmp(argv[i], "-h") == 0)) {
            usage(stdout);
            return 0;
        }
        if ((strcmp(argv[i], "--bus") == 0) && (i + 1 < argc)) {
            i++;
            *bus = argv[i];
        } else if (strncmp(argv[i], "--bus=", 6U) == 0) {
            *bus = argv[i] + 6;
        } else {
            fprintf(stderr, "canshim_hub: error: %s: unknown option or missing value (see "
                    "canshim_hub --help)\n", argv[i]);
            return 2;
        }
    }
    if ((*bus != NULL) && ((*bus)[0] != '\0') && !canshim_bus_ok(*bus)) {
        fprintf(stderr, "canshim_hub: error: bus name '%s': use 1 to %u of A-Z a-z 0-9 . _ -\n",
                *bus, CANSHIM_BUS_MAX);
        return 2;
    }
    return -1;
}

int main(int argc, char **argv)
{
    const char *bus = NULL;
    const int rc = parse(argc, argv, &bus);
    if (rc >= 0) {
        return rc;
    }
    const char *shown = ((bus != NULL) && (bus[0] != '\0')) ? bus : "(unnamed)";
    static hub_t h;
    sigset_t block;
    sigset_t orig;
    (void)sigemptyset(&block);
    (void)sigaddset(&block, SIGTERM);
    (void)sigaddset(&block, SIGINT);
    (void)sigprocmask(SIG_BLOCK, &block, &orig);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigaction(SIGTERM, &sa, NULL);
    /* Started in the background (by tools/with-bus), SIGINT comes ignored: Ctrl-C is then
     * for the command in the foreground, and the hub stays until that one has finished. */
    struct sigaction old;
    if ((sigaction(SIGINT, NULL, &old) != 0) || (old.sa_handler != SIG_IGN)) {
        (void)sigaction(SIGINT, &sa, NULL);
    }
    /* The hub ends with the process that started it (tools/with-bus), even one killed
     * without a chance to stop it: no hub is left behind holding a bus's name. */
    const pid_t parent = getppid();
    if ((prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) || (getppid() != parent)) {
        stop = 1;
    }
    const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    struct sockaddr_un me;
    const socklen_t ml = canshim_hub_address(&me, bus);
    if (fd < 0) {
        perror("canshim_hub: socket");
        return 1;
    }
    if (bind(fd, (struct sockaddr *)&me, ml) < 0) {
        if (errno == EADDRINUSE) {
            fprintf(stderr, "canshim_hub: error: bus %s already has a hub (its address is in "
                    "use): join it, or name another bus\n", shown);
            return 3;
        }
        perror("canshim_hub: bind");
        return 1;
    }
    printf("canshim_hub: ready on bus %s\n", shown);
    (void)fflush(stdout);
    struct pollfd p[CANSHIM_MAX_MEMBERS + 1];
    while (!stop) {
        p[0].fd = fd;
        p[0].events = POLLIN;
        for (unsigned i = 0U; i < h.n; i++) {
            p[i + 1U].fd = h.m[i].fd;
            p[i + 1U].events = (short)(POLLIN | ((h.m[i].count > 0U) ? POLLOUT : 0));
            p[i + 1U].revents = 0;
        }
        const unsigned np = h.n + 1U;
        const struct timespec zero = {0, 0};
        if (ppoll(p, np, (h.n_held > 0U) ? &zero : NULL, &orig) < 0) {
            if (errno == EINTR) {
                continue;
            }
            perror("canshim_hub: poll");
            return 1;
        }
        for (unsigned i = 0U; i + 1U < np; i++) {
            if ((p[i + 1U].revents & POLLOUT) != 0) {
                flush(&h, &h.m[i]);
            }
        }
        round_trip(&h);
        if ((p[0].revents & POLLIN) != 0) {
            for (unsigned k = 0U; k < 16U; k++) {
                const unsigned before = h.n;
                join(&h, fd);
                if (h.n == before) {
                    break;
                }
            }
        }
        reap(&h);
    }
    printf("canshim_hub: %lu frames forwarded, %lu dropped\n", h.forwarded, h.dropped);
    return 0;
}
