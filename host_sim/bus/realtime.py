"""Real time over the bus, on the firmware's clock: the firmware is the time master; on each
FW_SYNC the plant integrates one period with the command it holds, samples and answers, and
the firmware controls that sample at its next tick (firmware/app.h has the timing diagram).
The plant's time is k Ts whatever the wall clock does, so a run in which every period is
controlled is the SIL run; the result counts the periods that were not."""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from host_sim.bus import fastcodec, rt_settings
from host_sim.bus.firmware import FirmwareNotAnswering
from host_sim.bus.hil_result import HilResult, PeriodLog
from host_sim.bus.node import PlantNode
from host_sim.bus.protocol import FLAG_RESTART, STATUS_SIGNALS, status_value
from host_sim.support.interrupt import INTERRUPTIONS, signal_name


def run(node: PlantNode, steps: int | None = None, progress: bool = False,
        plant_rt: bool = True, rate_hz: float | None = None) -> HilResult:
    """Real time on the firmware's clock: on each FW_SYNC the plant advances one period
    with the command it holds (FW_ACTUATOR, sent just before the SYNC), samples and
    answers; the firmware controls that sample at its next tick (firmware/app.h has the
    timing diagram). The plant runs with host_sim.bus.rt_settings where permitted."""
    steps = steps or int(round(node.scenario.duration_s / node.ts))
    n, ts = node.n, node.ts
    x = [float(v) for v in node.scenario.plant.get("x0", [0.0] * n)]
    log = PeriodLog(steps, n)
    lay = fastcodec.layouts()
    sync_l, act_l = lay["FW_SYNC"], lay["FW_ACTUATOR"]
    enc = node.encoder
    send, recv = node.io()
    u, status, echo = float(node.params["u_safe"]), 0, -1
    # The first sample goes out under counter 1: a firmware that has seen no sample yet
    # echoes 0 in its waiting commands (u_safe), which must not pass for sample 0's answer.
    k, sent_counter, act_at = 0, 0, math.nan
    sent_at = [math.nan] * 256   # when each counter's sample went out
    started = False              # the firmware has answered the first sample
    attempts, max_attempts = 0, max(100, int(round(1.0 / ts)))  # start-up: up to ~1 s
    xm: list[float] = []
    xm_k = -1
    last_sync, fw_epoch, fw_last, fw_first = -1, 0, -1, -1
    raw_tlm: list[tuple[float, int, bytes]] = []
    node.plant.step(list(x), 0.0, 0.0, ts, node.scenario.substeps)  # warm the paths up
    node.ref.derivatives(0.0, n)
    while recv(False) is not None:  # SYNCs queued while the plant started are stale
        pass
    start, cpu0 = time.perf_counter(), time.process_time()
    every = max(steps // 10, 1)
    with (rt_settings.realtime() if plant_rt else rt_settings.none()) as got:
        node.rt_settings = got
        # SYNCs that queue while the settings are made (mlockall can take 100 ms) arrive in
        # a burst; until the firmware answers sample 0 each one only sends sample 0 again
        try:
            while k <= steps:
                item = recv(True)
                if item is None:
                    raise FirmwareNotAnswering(
                        f"no FW_SYNC for 1 s after period {k}: is the firmware running "
                        "in real time on this channel?")
                fid, data, t_rx = item
                if fid == act_l.frame_id:
                    if act_l.check_crc(data):
                        v = act_l.decode(data)
                        u, status, echo, act_at = v["U"], status_value(v), int(v["Echo"]), t_rx
                    continue
                if fid != sync_l.frame_id:
                    if 0x200 <= fid <= 0x206:
                        raw_tlm.append((t_rx, fid, data))
                    continue
                if not sync_l.check_crc(data):
                    node.bad_sync += 1
                    continue
                sv = sync_l.decode(data)
                c, fw_us = int(sv["Counter"]), int(sv["TimeUs"])
                if last_sync >= 0 and (c - last_sync) & 0xFF != 1:
                    node.lost_sync += ((c - last_sync) & 0xFF) - 1
                last_sync = c
                if fw_last >= 0 and fw_us < fw_last:
                    fw_epoch += 1 << 32
                fw_last = fw_us
                fw_now = fw_epoch + fw_us
                if k == 1 and not started and echo != sent_counter and \
                        attempts < max_attempts:
                    k = 0  # start-up: sample 0 again, under a new counter, until answered
                    attempts += 1
                elif k > 0:  # period k - 1 ends: log it, then advance with its command
                    started = True
                    t = (k - 1) * ts
                    # answered by the law: not by a safe output (the two-sources fault
                    # echoes each sample's counter with SAFE)
                    ok = echo == sent_counter and not status & STATUS_SIGNALS["Safe"]
                    log.add(k - 1, t, x, node.ref.derivatives(t, n), None,
                            act_at - sent_at[echo] if echo >= 0 else math.nan, u=u,
                            status=status, late=log.late[k - 1])
                    log.controlled[k - 1] = ok
                    node.dist.begin_period(k - 1)
                    x = node.plant.step(x, u, t, ts, node.scenario.substeps, node.dist)
                if k == steps:
                    break
                if k == 0:  # the run's clock starts at the sample it sends now
                    fw_first = fw_now
                log.fw_t[k], log.sync_rx[k] = (fw_now - fw_first) * 1e-6, t_rx
                sent_counter = (sent_counter + 1) & 0xFF
                if xm_k != k:  # the measurement noise is drawn once a period
                    xm, xm_k = node.dist.measured(x), k
                for fid2, d2 in enc.frames(sent_counter, k * node.ts_us, xm,
                                           FLAG_RESTART if k == 0 else 0):
                    send(fid2, d2)
                sent_at[sent_counter] = time.perf_counter()
                log.late[k] = sent_at[sent_counter] - t_rx  # the plant's answer time
                k += 1
                if progress and k % every == 0:
                    print(f"  hil real time {node.case.name}: {100 * k // steps}%",
                          file=sys.stderr, flush=True)
        except INTERRUPTIONS as exc:
            log.interrupted = signal_name(exc)
    wall = time.perf_counter() - start
    node.plant_cpu = (time.process_time() - cpu0) / wall if wall > 0 else 0.0
    node.decode_telemetry(raw_tlm, fw_first if fw_first >= 0 else 0)
    node.startup_resends = attempts
    res = log.result(node, "realtime", wall)
    period = 1.0 / rate_hz if rate_hz else ts  # the firmware's tick: the plant's deadline
    res.missed_deadlines = int(np.sum(res.plant_late_s > period))
    return res

