/**
 * @file canshim_hub.c
 * @brief The hub of the stand-in CAN bus (see canshim.c): every datagram a member sends goes
 *        to all the other members. A timing instrument, not CAN. Runs until SIGTERM/SIGINT;
 *        prints how many frames it forwarded and dropped (a member's queue full).
 */
#include <errno.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "canshim.h"

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

int main(void)
{
    struct sockaddr_un members[CANSHIM_MAX_MEMBERS];
    socklen_t lens[CANSHIM_MAX_MEMBERS];
    unsigned n = 0U;
    unsigned long forwarded = 0UL;
    unsigned long dropped = 0UL;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)sigaction(SIGINT, &sa, NULL);
    /* An AF_UNIX datagram socket queues 10 datagrams by default (net.unix.max_dgram_qlen):
     * a member that reads a burst of telemetry and DAQ late would lose frames a vcan socket
     * (hundreds of frames of receive buffer) keeps. The namespace's own limit is raised,
     * before any socket is made. */
    FILE *q = fopen("/proc/sys/net/unix/max_dgram_qlen", "w");
    const int raised = (q != NULL) && (fputs("512\n", q) >= 0);
    if ((q == NULL) || (fclose(q) != 0) || !raised) {
        printf("canshim_hub: note: could not raise net.unix.max_dgram_qlen (a member's queue "
               "holds 10 frames)\n");
    }
    const int fd = socket(AF_UNIX, SOCK_DGRAM, 0);
    struct sockaddr_un me;
    memset(&me, 0, sizeof me);
    me.sun_family = AF_UNIX;
    memcpy(me.sun_path, CANSHIM_HUB, sizeof CANSHIM_HUB - 1U);
    const socklen_t ml = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + sizeof CANSHIM_HUB - 1U);
    if ((fd < 0) || (bind(fd, (struct sockaddr *)&me, ml) < 0)) {
        perror("canshim_hub: bind");
        return 1;
    }
    const int big = 1 << 20;
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
    /* A datagram in a member's queue is charged to the hub's send buffer until read: a large
     * one (past wmem_max with SO_SNDBUFFORCE, as root) so that one slow member cannot stall
     * the hub's sends to all the others. */
    const int huge = 1 << 24;
    if (setsockopt(fd, SOL_SOCKET, SO_SNDBUFFORCE, &huge, sizeof huge) != 0) {
        (void)setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &huge, sizeof huge);
    }
    printf("canshim_hub: ready\n");
    (void)fflush(stdout);
    while (!stop) {
        unsigned char buf[80];
        struct sockaddr_un from;
        socklen_t fl = sizeof from;
        const ssize_t len = recvfrom(fd, buf, sizeof buf, 0, (struct sockaddr *)&from, &fl);
        if (len < 0) {
            if (errno == EINTR) {
                continue;
            }
            perror("canshim_hub: recvfrom");
            return 1;
        }
        unsigned me_i = n;
        for (unsigned i = 0U; i < n; i++) {
            if ((lens[i] == fl) && (memcmp(&members[i], &from, fl) == 0)) {
                me_i = i;
            }
        }
        if ((len == 1) && (buf[0] == 'H')) {
            if ((me_i == n) && (n < CANSHIM_MAX_MEMBERS)) {
                members[n] = from;
                lens[n] = fl;
                n++;
            }
            continue;
        }
        if ((len == 1) && (buf[0] == 'B')) {
            if (me_i < n) {
                members[me_i] = members[n - 1U];
                lens[me_i] = lens[n - 1U];
                n--;
            }
            continue;
        }
        for (unsigned i = 0U; i < n; i++) {
            if (i == me_i) {
                continue;
            }
            if (sendto(fd, buf, (size_t)len, MSG_DONTWAIT, (struct sockaddr *)&members[i], lens[i]) == len) {
                forwarded++;
            } else {
                dropped++;
            }
        }
    }
    printf("canshim_hub: %lu frames forwarded, %lu dropped\n", forwarded, dropped);
    return 0;
}
