"""What the machine took from a real-time run, measured beside it in the same seconds: the CPU
time the hypervisor stole (/proc/stat's steal, before and after) and the stalls a probe saw
(a thread that sleeps 1 ms on CLOCK_MONOTONIC in a loop, off the firmware's CPU, and records
how late each wake-up came). `python -m host_sim rtbench` appends both to its real-time line.

A stall is a wake-up more than THRESHOLD_S later than the sleep asked for; its length is that
lateness (the time the probe's CPU, or the scheduler, kept it from running). The arithmetic
(the parser of /proc/stat, the steal share, the stall summary of a list of wake-up times) is
separate from the measuring, so that it can be checked on given numbers.
"""
from __future__ import annotations

import os
import threading
import time
from array import array
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

PERIOD_S = 1e-3       # the probe's sleep
THRESHOLD_S = 1e-3    # late by more than this: a stall
PRIORITY = 1          # SCHED_FIFO, below everything of ours (plant 40, firmware 50, hub 60)


@dataclass(frozen=True)
class CpuTimes:
    """One line of /proc/stat, in clock ticks: all the time accounted, and the stolen part."""

    total: int
    steal: int


def parse_proc_stat(text: str, cpu: str = "cpu") -> CpuTimes:
    """The times of one line of /proc/stat ("cpu" for all CPUs, "cpu1" for one). Its fields
    are user nice system idle iowait irq softirq steal guest guest_nice; guest and guest_nice
    are already inside user and nice, so the total is the first eight. ValueError when the
    line is missing or short."""
    for line in text.splitlines():
        fields = line.split()
        if fields and fields[0] == cpu:
            if len(fields) < 9:
                raise ValueError(f"/proc/stat: the {cpu} line has {len(fields) - 1} fields, "
                                 "not the 8 (with steal) of Linux 2.6.11 and later")
            ticks = [int(f) for f in fields[1:9]]
            return CpuTimes(total=sum(ticks), steal=ticks[7])
    raise ValueError(f"/proc/stat: no {cpu} line")


def read_cpu_times(cpu: str = "cpu", path: Path = Path("/proc/stat")) -> CpuTimes | None:
    """This machine's times now (None where there is no /proc/stat)."""
    try:
        return parse_proc_stat(path.read_text(), cpu)
    except (OSError, ValueError):
        return None


def steal_percent(before: CpuTimes, after: CpuTimes) -> float:
    """The stolen share of all the CPU time accounted between the two readings, in %."""
    total = after.total - before.total
    return 100.0 * (after.steal - before.steal) / total if total > 0 else 0.0


@dataclass(frozen=True)
class Stalls:
    """The probe's wake-ups summarised: how many, over how long, and those late by more than
    the threshold (their number, total and longest lateness)."""

    wakes: int
    seconds: float
    count: int
    total_ms: float
    longest_ms: float


def summarise(wakes: Sequence[float], period_s: float = PERIOD_S,
              threshold_s: float = THRESHOLD_S) -> Stalls:
    """Stalls from the wake-up times (s, increasing; the first is the start): each gap longer
    than the sleep by more than threshold_s is a stall of that excess. Gaps, not a fixed
    schedule, so that one stall is counted once and not in every later wake-up."""
    late = [b - a - period_s for a, b in zip(wakes, wakes[1:])]
    over = [d for d in late if d > threshold_s]
    return Stalls(wakes=max(len(wakes) - 1, 0),
                  seconds=wakes[-1] - wakes[0] if len(wakes) > 1 else 0.0,
                  count=len(over), total_ms=1e3 * sum(over),
                  longest_ms=1e3 * max(over, default=0.0))


def probe_cpu(firmware_cpu: int | None) -> int | None:
    """The CPU the probe runs on: the first this process may use other than the firmware's
    (None: wherever the scheduler puts it, when the firmware is not pinned or there is no
    other CPU)."""
    if firmware_cpu is None:
        return None
    others = sorted(set(os.sched_getaffinity(0)) - {firmware_cpu})
    return others[0] if others else None


@dataclass(frozen=True)
class MachineReading:
    """What the machine took in a window: the stalls, the steal of all CPUs and of the
    firmware's, and where the probe ran."""

    stalls: Stalls
    steal_pct: float | None
    steal_fw_cpu_pct: float | None
    placement: str


class StallProbe:
    """`with StallProbe(firmware_cpu) as p: run()`, then p.reading: the probe thread runs
    exactly while the block does, with /proc/stat read at its start and end."""

    def __init__(self, firmware_cpu: int | None) -> None:
        self.firmware_cpu = firmware_cpu
        self.cpu = probe_cpu(firmware_cpu)
        self.reading: MachineReading | None = None
        self._wakes = array("d")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="stall-probe", daemon=True)
        self._sched = "SCHED_OTHER"
        self._times: tuple[CpuTimes | None, CpuTimes | None] = (None, None)

    def _loop(self) -> None:
        if self.cpu is not None:
            os.sched_setaffinity(0, {self.cpu})  # this thread only (Linux)
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PRIORITY))
            self._sched = f"SCHED_FIFO {PRIORITY}"
        except (OSError, AttributeError):
            pass  # not permitted: a plain thread, whose lateness includes the scheduler's
        wakes, clock, sleep, stop = self._wakes, time.monotonic, time.sleep, self._stop
        wakes.append(clock())
        while not stop.is_set():
            sleep(PERIOD_S)
            wakes.append(clock())

    def __enter__(self) -> StallProbe:
        self._times = (read_cpu_times(), self._fw_times())
        self._thread.start()
        return self

    def _fw_times(self) -> CpuTimes | None:
        return None if self.firmware_cpu is None else read_cpu_times(f"cpu{self.firmware_cpu}")

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        after, after_fw = read_cpu_times(), self._fw_times()
        before, before_fw = self._times
        where = "beside the run" if self.cpu is None else f"on CPU {self.cpu}"
        self.reading = MachineReading(
            stalls=summarise(self._wakes),
            steal_pct=steal_percent(before, after) if before and after else None,
            steal_fw_cpu_pct=(steal_percent(before_fw, after_fw)
                              if before_fw and after_fw else None),
            placement=f"{where}, {self._sched}")


def machine_suffix(lost: int, r: MachineReading) -> str:
    """What the real-time line gains: `, lost L periods, machine stalled M ms (steal S %)`,
    M the probe's total stalled time in the run's seconds."""
    steal = "?" if r.steal_pct is None else f"{r.steal_pct:.1f}"
    return f", lost {lost} periods, machine stalled {r.stalls.total_ms:.0f} ms (steal {steal} %)"


def machine_detail(r: MachineReading) -> str:
    """The indented line under it: the probe's figures in full."""
    s = r.stalls
    fw = ("" if r.steal_fw_cpu_pct is None
          else f", on the firmware's CPU {r.steal_fw_cpu_pct:.1f} %")
    return (f"  machine in the run's {s.seconds:.1f} s: probe {r.placement}, {s.wakes} "
            f"wake-ups of {PERIOD_S * 1e3:g} ms, {s.count} late by more than "
            f"{THRESHOLD_S * 1e3:g} ms, {s.total_ms:.0f} ms in all, longest {s.longest_ms:.1f} "
            f"ms; steal {'?' if r.steal_pct is None else f'{r.steal_pct:.1f}'} % of all CPU "
            f"time{fw}")
