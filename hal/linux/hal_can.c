/**
 * @file hal_can.c
 * @brief Linux HAL CAN: a SocketCAN raw socket, non-blocking, kernel acceptance filters for
 *        the ids the firmware reads, error frames enabled and counted.
 */
#define _GNU_SOURCE /* ppoll: microsecond waits */
#include "hal_can.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <poll.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"

static int sock = -1;
static hal_can_stats_t stats;
static uint32_t overruns_at_open; /* rx_overruns before this socket: the count persists */

hal_status_t hal_can_open(const char *channel, const hal_can_filter_t ids[], unsigned n_ids)
{
    struct can_filter filters[16];
    struct ifreq ifr;
    struct sockaddr_can addr;
    if ((channel == NULL) || (strlen(channel) >= sizeof ifr.ifr_name) || (n_ids == 0U) ||
        (n_ids > 16U)) {
        hal_set_error("bad CAN channel name or id list");
        return HAL_ERR_ARG;
    }
    hal_can_close();
    sock = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (sock < 0) {
        hal_set_error("this kernel has no SocketCAN (socket(PF_CAN, SOCK_RAW): %s). Load the "
                      "can and can-raw modules (modprobe can-raw), or run inside "
                      "tools/vm/run-in-vm.sh, which boots a kernel that has them",
                      strerror(errno));
        return HAL_ERR_NO_CAN;
    }
    memset(&ifr, 0, sizeof ifr);
    (void)strncpy(ifr.ifr_name, channel, sizeof ifr.ifr_name - 1U);
    if (ioctl(sock, SIOCGIFINDEX, &ifr) < 0) {
        hal_set_error("no CAN interface '%s' (%s). Create a virtual one with: "
                      "ip link add dev %s type vcan && ip link set up %s (as root; needs the "
                      "vcan module), or name an existing one with --can",
                      channel, strerror(errno), channel, channel);
        hal_can_close();
        return HAL_ERR_NO_INTERFACE;
    }
    const int ifindex = ifr.ifr_ifindex;
    if ((ioctl(sock, SIOCGIFFLAGS, &ifr) == 0) && ((ifr.ifr_flags & IFF_UP) == 0)) {
        hal_set_error("CAN interface '%s' is down: ip link set up %s", channel, channel);
        hal_can_close();
        return HAL_ERR_NO_INTERFACE;
    }
    for (unsigned i = 0U; i < n_ids; i++) {
        filters[i].can_id = ids[i].id & CAN_SFF_MASK;
        filters[i].can_mask = (ids[i].mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if ((setsockopt(sock, SOL_CAN_RAW, CAN_RAW_FILTER, filters,
                    (socklen_t)(n_ids * sizeof filters[0])) < 0) ||
        (setsockopt(sock, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)) {
        hal_set_error("setsockopt(CAN_RAW_FILTER, CAN_RAW_ERR_FILTER): %s", strerror(errno));
        hal_can_close();
        return HAL_ERR_IO;
    }
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (bind(sock, (struct sockaddr *)&addr, sizeof addr) < 0) {
        hal_set_error("bind to %s: %s", channel, strerror(errno));
        hal_can_close();
        return HAL_ERR_IO;
    }
    const int fl = fcntl(sock, F_GETFL, 0);
    if ((fl < 0) || (fcntl(sock, F_SETFL, fl | O_NONBLOCK) < 0)) {
        hal_set_error("fcntl(O_NONBLOCK): %s", strerror(errno));
        hal_can_close();
        return HAL_ERR_IO;
    }
    overruns_at_open = stats.rx_overruns;
    return HAL_OK;
}


int hal_can_receive(hal_can_frame_t *f)
{
    struct can_frame fr;
    for (;;) {
        const ssize_t n = read(sock, &fr, sizeof fr);
        if (n < 0) {
            if ((errno == EAGAIN) || (errno == EWOULDBLOCK)) {
                return 0;
            }
            if (errno == EINTR) {
                continue;
            }
            stats.rx_errors++;
            hal_set_error("read from CAN socket: %s", strerror(errno));
            return (int)HAL_ERR_IO;
        }
        if ((size_t)n != sizeof fr) {
            stats.rx_errors++;
            continue;
        }
        if ((fr.can_id & CAN_ERR_FLAG) != 0U) {
            stats.error_frames++;
            if ((fr.can_id & CAN_ERR_BUSOFF) != 0U) {
                stats.bus_off++;
            }
            if ((fr.can_id & CAN_ERR_CNT) != 0U) {
                stats.tx_error_counter = fr.data[6];
                stats.rx_error_counter = fr.data[7];
            }
            continue;
        }
        f->id = fr.can_id & CAN_SFF_MASK;
        memcpy(f->data, fr.data, 8U);
        f->len = (fr.can_dlc > 8U) ? 8U : fr.can_dlc; /* the protocol rejects any len != 8 */
        stats.rx_frames++;
        return 1;
    }
}

hal_status_t hal_can_send(const hal_can_frame_t *f)
{
    struct can_frame fr;
    memset(&fr, 0, sizeof fr);
    fr.can_id = f->id & CAN_SFF_MASK;
    fr.can_dlc = (f->len > 8U) ? 8U : f->len;
    memcpy(fr.data, f->data, fr.can_dlc);
    const ssize_t n = write(sock, &fr, sizeof fr);
    if (n == (ssize_t)sizeof fr) {
        stats.tx_frames++;
        return HAL_OK;
    }
    stats.tx_dropped++;
    if ((n < 0) && ((errno == ENOBUFS) || (errno == EAGAIN) || (errno == EWOULDBLOCK))) {
        return HAL_ERR_TX_FULL;
    }
    hal_set_error("write to CAN socket: %s", (n < 0) ? strerror(errno) : "short write");
    return HAL_ERR_IO;
}

hal_status_t hal_can_wait(uint32_t timeout_us)
{
    struct pollfd p = {sock, POLLIN, 0};
    const struct timespec t = {(time_t)(timeout_us / 1000000U),
                               (long)(timeout_us % 1000000U) * 1000L};
    const int r = ppoll(&p, 1, &t, NULL);
    return (r > 0) ? HAL_OK : HAL_ERR_TIMEOUT;
}

/* The kernel's count of frames this socket dropped from its full receive queue, as it is now
 * (SO_MEMINFO's SK_MEMINFO_DROPS). SO_RXQ_OVFL would only report it with the next frame
 * received, so the drops after the last one read would go uncounted. */
static void update_drop_count(void)
{
    uint32_t mem[SK_MEMINFO_VARS];
    socklen_t len = (socklen_t)sizeof mem;
    if ((sock >= 0) && (getsockopt(sock, SOL_SOCKET, SO_MEMINFO, mem, &len) == 0) &&
        (len >= (socklen_t)((SK_MEMINFO_DROPS + 1) * sizeof mem[0]))) {
        stats.rx_overruns = overruns_at_open + mem[SK_MEMINFO_DROPS];
    }
}

void hal_can_stats(hal_can_stats_t *s)
{
    update_drop_count();
    *s = stats;
}

void hal_can_close(void)
{
    update_drop_count();
    if (sock >= 0) {
        (void)close(sock);
        sock = -1;
    }
}
