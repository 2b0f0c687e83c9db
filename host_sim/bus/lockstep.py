"""Lockstep over the bus: the plant sends a sample (PLANT_TIME with its time and
PLANT_X1..Xn), waits for the FW_ACTUATOR that echoes its counter, then integrates one period.
The firmware ticks on each sample, so the run is the SIL run, number for number."""
from __future__ import annotations

import sys
import time
from collections.abc import Callable

from host_sim.bus import fastcodec
from host_sim.bus.firmware import FirmwareNotAnswering
from host_sim.bus.hil_result import HilResult, PeriodLog
from host_sim.bus.node import PlantNode
from host_sim.bus.protocol import FLAG_LOCKSTEP, FLAG_RESTART, Actuator, status_value
from host_sim.support.interrupt import INTERRUPTIONS, signal_name

OnStep = Callable[[PlantNode, int], None]


def run(node: PlantNode, steps: int | None = None, answer_timeout_s: float = 2.0,
        max_outage_s: float = 30.0, progress: bool = False,
        on_step: OnStep | None = None) -> HilResult:
    """Lockstep run of steps periods (default: the scenario's); a missing answer is resent
    under a new counter until max_outage_s. on_step(node, k) is called before period k."""
    steps = steps or int(round(node.scenario.duration_s / node.ts))
    n = node.n
    x = [float(v) for v in node.scenario.plant.get("x0", [0.0] * n)]
    log = PeriodLog(steps, n)
    counter = 0
    start = time.perf_counter()
    try:
        _loop(node, steps, x, log, counter, answer_timeout_s, max_outage_s, progress,
              on_step)
    except INTERRUPTIONS as exc:
        log.interrupted = signal_name(exc)
    wall = time.perf_counter() - start
    node.decode_telemetry(node.raw_tlm)
    return log.result(node, "lockstep", wall)

def _loop(node: PlantNode, steps: int, x: list[float], log: PeriodLog, counter: int,
          answer_timeout_s: float, max_outage_s: float, progress: bool,
          on_step: OnStep | None) -> None:
    n = node.n
    for k in range(steps):
        t = k * node.ts
        if on_step is not None:
            on_step(node, k)
        act, sent = None, 0.0
        xm = node.dist.measured(x)  # once per period, resent as it is
        outage_end = time.monotonic() + max_outage_s
        while act is None:
            counter = (counter + 1) & 0xFF
            flags = FLAG_LOCKSTEP | (FLAG_RESTART if k == 0 else 0)
            sent = node.send_sample(counter, k * node.ts_us, xm, flags)
            act = _await_echo(node, counter, answer_timeout_s)
            if act is None:
                node.outages += 1
                if time.monotonic() > outage_end:
                    raise FirmwareNotAnswering(
                        f"the firmware did not answer sample {k} (t = {t:.3f} s) for "
                        f"{max_outage_s:g} s")
                print(f"  hil: no answer to sample {k} within {answer_timeout_s:g} s; "
                      "resending", file=sys.stderr)
        log.add(k, t, x, node.ref.derivatives(t, n), act, act.timestamp - sent)
        node.dist.begin_period(k)
        x = node.plant.step(x, act.u, t, node.ts, node.scenario.substeps, node.dist)
        if progress and (k + 1) % max(steps // 10, 1) == 0:
            print(f"  hil lockstep {node.case.name}: {100 * (k + 1) // steps}%",
                  file=sys.stderr, flush=True)

def _await_echo(node: PlantNode, counter: int, timeout_s: float) -> Actuator | None:
    """The FW_ACTUATOR that echoes counter (not stale), or None after timeout_s; telemetry
    frames that arrive meanwhile are kept raw."""
    recv = node.io()[1]
    act_l = fastcodec.layouts()["FW_ACTUATOR"]
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        item = recv(True)  # at most 1 s
        if item is None:
            continue
        fid, data, t_rx = item
        if fid == act_l.frame_id:
            if len(data) == 8 and act_l.check_crc(data):
                v = act_l.decode(data)
                act = Actuator(counter=int(v["Counter"]), u=v["U"], status=status_value(v),
                               echo=int(v["Echo"]), timestamp=t_rx)
                if act.echo == counter and not act.has("stale"):
                    return act
        elif 0x200 <= fid <= 0x206:
            node.raw_tlm.append((t_rx, fid, data))
    return None

