/**
 * @file hal_timer.c
 * @brief Linux HAL timer: absolute deadlines on CLOCK_MONOTONIC with clock_nanosleep,
 *        overrun counting, a lateness histogram, SCHED_FIFO and mlockall when permitted,
 *        and two Linux-only placements (hal_linux.h): a busy-wait before each deadline and
 *        a CPU to run on.
 */
#define _GNU_SOURCE /* sched_setaffinity, CPU_SET */
#include "hal_timer.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "hal_linux.h"
#include "lateness.h"

#define HIST_BINS 20000U /* 1 us bins up to 20 ms; later wake-ups land in the last bin */

static struct timespec next;
static uint32_t period;
static uint32_t spin;
static hal_timer_stats_t stats;
static uint32_t bins[HIST_BINS];
static lateness_hist_t hist;
static hal_tick_fn_t tick_fn;
static void *tick_ctx;

void hal_timer_on_tick(hal_tick_fn_t fn, void *ctx)
{
    tick_fn = fn;
    tick_ctx = ctx;
}

uint64_t hal_time_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000U + (uint64_t)ts.tv_nsec / 1000U;
}

static void advance(struct timespec *t, uint32_t us)
{
    t->tv_nsec += (long)us * 1000L;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

static int64_t diff_us(const struct timespec *a, const struct timespec *b)
{
    return ((int64_t)a->tv_sec - (int64_t)b->tv_sec) * 1000000 +
           ((int64_t)a->tv_nsec - (int64_t)b->tv_nsec) / 1000;
}

hal_status_t hal_timer_start(uint32_t period_us)
{
    if (period_us == 0U) {
        hal_set_error("timer period must be > 0");
        return HAL_ERR_ARG;
    }
    if ((spin > 0U) && (spin >= period_us / 2U)) {
        hal_set_error("a spin of %u us needs a period of more than %u us (it is %u us)",
                      (unsigned)spin, 2U * (unsigned)spin, (unsigned)period_us);
        return HAL_ERR_ARG;
    }
    period = period_us;
    memset(&stats, 0, sizeof stats);
    lateness_init(&hist, bins, HIST_BINS);
    (void)clock_gettime(CLOCK_MONOTONIC, &next);
    advance(&next, period);
    return HAL_OK;
}

hal_status_t hal_timer_wait(void)
{
    struct timespec now;
    (void)clock_gettime(CLOCK_MONOTONIC, &now);
    while (diff_us(&now, &next) >= (int64_t)period) {
        stats.overruns++; /* a whole period already gone: skip it */
        advance(&next, period);
    }
    struct timespec wake = next;
    if (spin > 0U) { /* wake early, then busy-wait to the deadline */
        wake.tv_nsec -= (long)spin * 1000L;
        while (wake.tv_nsec < 0L) {
            wake.tv_nsec += 1000000000L;
            wake.tv_sec--;
        }
    }
    const int r = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, NULL);
    if (r == EINTR) {
        return HAL_ERR_IO;
    }
    (void)clock_gettime(CLOCK_MONOTONIC, &now);
    if ((spin > 0U) && (diff_us(&now, &next) < 0)) {
        stats.spun++;
        while (diff_us(&now, &next) < 0) {
            (void)clock_gettime(CLOCK_MONOTONIC, &now);
        }
    }
    lateness_add(&hist, diff_us(&now, &next));
    stats.periods++;
    advance(&next, period);
    if (tick_fn != NULL) {
        tick_fn(tick_ctx);
    }
    return HAL_OK;
}

uint64_t hal_linux_timer_deadline_us(void)
{
    return (period == 0U) ? 0U
                          : (uint64_t)next.tv_sec * 1000000U + (uint64_t)next.tv_nsec / 1000U;
}

void hal_timer_stats(hal_timer_stats_t *s)
{
    *s = stats;
    s->late_max_us = hist.max_us;
    s->late_p50_us = lateness_percentile(&hist, 500U);
    s->late_p99_us = lateness_percentile(&hist, 990U);
}

hal_status_t hal_realtime_setup(int priority)
{
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    const int lock = mlockall(MCL_CURRENT | MCL_FUTURE);
    const int lock_err = errno;
    const int fifo = sched_setscheduler(0, SCHED_FIFO, &sp);
    const int fifo_err = errno;
    if ((lock == 0) && (fifo == 0)) {
        return HAL_OK;
    }
    hal_set_error("running without %s%s%s: %s. Timing will be noisier; run as root or grant "
                  "CAP_SYS_NICE and CAP_IPC_LOCK (setcap cap_sys_nice,cap_ipc_lock+ep)",
                  (fifo != 0) ? "SCHED_FIFO" : "", ((fifo != 0) && (lock != 0)) ? " and " : "",
                  (lock != 0) ? "mlockall" : "", strerror((fifo != 0) ? fifo_err : lock_err));
    return HAL_ERR_NOT_PERMITTED;
}

void hal_linux_timer_spin(uint32_t spin_us)
{
    spin = spin_us;
}

hal_status_t hal_linux_pin_cpu(unsigned cpu)
{
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if ((sched_getaffinity(0, sizeof allowed, &allowed) != 0) || (cpu >= (unsigned)CPU_SETSIZE) ||
        !CPU_ISSET(cpu, &allowed)) {
        char list[256] = "";
        size_t len = 0U;
        for (unsigned i = 0U; (i < (unsigned)CPU_SETSIZE) && (len + 8U < sizeof list); i++) {
            if (CPU_ISSET(i, &allowed)) {
                len += (size_t)snprintf(list + len, sizeof list - len, "%s%u",
                                        (len > 0U) ? "," : "", i);
            }
        }
        hal_set_error("CPU %u is not one this process may use (allowed: %s)", cpu, list);
        return HAL_ERR_ARG;
    }
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) {
        hal_set_error("cannot pin to CPU %u: %s", cpu, strerror(errno));
        return HAL_ERR_ARG;
    }
    return HAL_OK;
}
