"""What the live view shows, decoded from the firmware's telemetry on the bus or from a
recorded log (.log, .asc, .blf, .mf4); host_sim.monitor.page draws it.

Telemetry groups are placed on the firmware's clock by their FW_TLM_TIME (real time: the
firmware's clock; lockstep: the controller's); FW_ACTUATOR frames, which carry no time, are
placed by their arrival, shifted onto that clock by the last group's arrival. S_LIM and
u_max come from --params, or are read over XCP from the running firmware (no key needed to
read), again every 2 s so that a calibration shows.
"""
from __future__ import annotations

import gc
import math
import struct
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from host_sim.bus import protocol

ROLLOVER = 50_000  # points kept per line on the page
STATES = {0: "running", 1: "waiting", 2: "stale", 3: "two sources"}

@dataclass
class Telemetry:
    """What the decoder has seen, taken by the page in pieces (thread-safe)."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    t: list[float] = field(default_factory=list)        # group times, s
    s: list[float] = field(default_factory=list)
    s_delta: list[float] = field(default_factory=list)
    u_c: list[float] = field(default_factory=list)
    u_sw: list[float] = field(default_factory=list)
    state: list[float] = field(default_factory=list)
    t_u: list[float] = field(default_factory=list)      # FW_ACTUATOR times, s
    u: list[float] = field(default_factory=list)
    theta: dict[tuple[int, int], float] = field(default_factory=dict)  # (net, index) -> value
    frames: int = 0
    fw_frames: int = 0              # of those, the firmware's (FW_ACTUATOR, telemetry)
    stale_faults: int = 0
    s_lim: float = math.nan
    u_max: float = math.nan
    u_min: float = math.nan         # nan: -u_max (the symmetric range)
    limits_from: str = ""
    s_unit: str = "m/s"             # the plant's units (a design's meta.units), else the
    u_unit: str = "N"               # paper plant's
    u_name: str = "u"
    # decoder state
    _group: dict[str, float] = field(default_factory=dict)
    _epoch: int = 0
    _last_us: int | None = None
    _t0_us: int | None = None
    _offset: float | None = None    # group time - arrival time of the last group

    def feed(self, msg: can.Message) -> None:
        """One frame (from the bus or a log)."""
        fid = msg.arbitration_id
        with self.lock:
            self.frames += 1
            if fid == 0x180:
                act = protocol.decode_actuator(msg)
                self.fw_frames += act is not None
                if act is not None and self._offset is not None:
                    self.t_u.append(msg.timestamp + self._offset)
                    self.u.append(act.u)
                return
            tlm = protocol.decode_telemetry(msg)
            if tlm is None:
                return
            self.fw_frames += 1
            name, v = tlm
            if name == "FW_TLM_METRIC":
                self._group.update(S=v["S"], SDelta=v["SDelta"])
            elif name == "FW_TLM_CONTROL":
                self._group.update(Uc=v["Uc"], Usw=v["Usw"])
            elif name == "FW_TLM_THETA":
                self.theta[(int(v["Net"]), int(v["Index"]))] = float(v["Value"])
            elif name == "FW_TLM_HEALTH":
                self._group["FaultState"] = v["FaultState"]
            elif name == "FW_TLM_COUNTERS":
                self.stale_faults = int(v.get("StaleFaults", self.stale_faults))
            elif name == "FW_TLM_TIME":
                t = self._time(int(v["TimeUs"]))
                g, self._group = self._group, {}
                self._offset = t - msg.timestamp
                self.t.append(t)
                self.s.append(g.get("S", math.nan))
                self.s_delta.append(g.get("SDelta", math.nan))
                self.u_c.append(g.get("Uc", math.nan))
                self.u_sw.append(g.get("Usw", math.nan))
                self.state.append(g.get("FaultState", math.nan))

    def _time(self, us: int) -> float:
        """TimeUs unwrapped past 2^32, in s from the first group."""
        if self._last_us is not None and us < self._last_us - (1 << 31):
            self._epoch += 1 << 32
        self._last_us = us
        full = self._epoch + us
        if self._t0_us is None:
            self._t0_us = full
        return (full - self._t0_us) * 1e-6

    def take(self, since: dict[str, int]) -> dict[str, Any]:
        """What is new since the counts in since (updated), and the latest estimates."""
        with self.lock:
            n, m = since.get("g", 0), since.get("u", 0)
            out = {"g": dict(t=self.t[n:], S=self.s[n:], S_Delta=self.s_delta[n:],
                             u_c=self.u_c[n:], u_sw=self.u_sw[n:], state=self.state[n:]),
                   "u": dict(t=self.t_u[m:], u=self.u[m:]),
                   "theta": dict(self.theta), "frames": self.frames,
                   "stale_faults": self.stale_faults, "s_lim": self.s_lim,
                   "u_max": self.u_max,
                   "u_min": -self.u_max if math.isnan(self.u_min) else self.u_min,
                   "limits_from": self.limits_from}
            since["g"], since["u"] = len(self.t), len(self.t_u)
            return out


LOG_SUFFIXES = (".log", ".asc", ".blf", ".mf4")  # what host_sim hil records


def _bad(path: Path, what: str) -> ValueError:
    return ValueError(f"{path}: {what}")


def log_frames(path: Path) -> Iterator[can.Message]:
    """The frames of a recorded bus log, with a ValueError naming the file when it is none
    (another format, or not a file), is unreadable or was cut short (a .log's last line, an
    .asc's end marker, a .blf's frame count and size against its header)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in LOG_SUFFIXES:
        raise _bad(path, f"a {suffix or 'file without a suffix'} is no bus log: give the .log, "
                   ".asc, .blf or .mf4 that python -m host_sim hil records beside its signals "
                   "CSV (_bus.log, _bus.asc, _bus.blf, _bus.mf4)")
    if not path.is_file():
        raise _bad(path, "no such log" if not path.exists() else "not a regular file")
    with open(path, "rb") as f:
        head = f.read(8)
        f.seek(max(path.stat().st_size - 64, 0))
        tail = f.read()
    if not head:
        raise _bad(path, "is empty: no frames to show")
    if suffix == ".mf4" and not head.startswith(b"MDF"):
        raise _bad(path, "is no MF4 file (it does not begin with MDF)")
    if suffix == ".blf" and not head.startswith(b"LOGG"):
        raise _bad(path, "is no BLF file (it does not begin with LOGG)")
    if suffix == ".log" and not tail.endswith(b"\n"):
        raise _bad(path, "was cut short: its last line is incomplete")
    if suffix == ".asc" and b"End TriggerBlock" not in tail:
        raise _bad(path, "was cut short: it has no 'End TriggerBlock' at its end")
    if suffix == ".mf4":
        from host_sim.support.deferred_mf4 import mf4
        mf4()  # python-can's MF4 reader, with asammdf
    n, failed, hook = 0, "", sys.unraisablehook
    try:
        reader = can.LogReader(str(path))
        for msg in reader:
            n += 1
            yield msg
    except (ValueError, IndexError, KeyError, struct.error, EOFError, OSError) as exc:
        failed = f"at frame {n + 1}: {exc}"
        sys.unraisablehook = _ignore  # before the traceback (and the reader) goes
    except Exception as exc:  # noqa: BLE001 - asammdf's and python-can's own errors
        failed = f"{type(exc).__name__}: {exc}"
        sys.unraisablehook = _ignore
    if failed:
        try:  # the half-made reader's destructor reports 'Exception ignored' otherwise
            gc.collect()
        finally:
            sys.unraisablehook = hook
        raise _bad(path, f"is not a readable {suffix} bus log ({failed})")
    if suffix == ".blf":
        count, size = getattr(reader, "object_count", 0), getattr(reader, "file_size", 0)
        if size and path.stat().st_size < size:
            raise _bad(path, f"was cut short: {path.stat().st_size} of the {size} bytes its "
                       "header names")
        if count and n < count // 2:  # a CAN frame is one object; others are few
            raise _bad(path, f"was cut short: {n} frames of the {count} objects its header "
                       "names")
    if n == 0:
        raise _bad(path, "holds no frames")


def _ignore(_unraisable: Any) -> None:
    """An unraisablehook that says nothing."""


def _check_firmware(path: Path, tel: Telemetry) -> None:
    if tel.fw_frames == 0:
        raise _bad(path, f"holds {tel.frames} frames, none of them the firmware's "
                   "(FW_ACTUATOR or its telemetry): is it the log of this bus?")


def load_log(tel: Telemetry, path: Path) -> None:
    """Feed a whole recorded log at once (ValueError, naming the file, when it is no bus log
    or holds nothing of the firmware's)."""
    for msg in log_frames(path):
        tel.feed(msg)
    _check_firmware(path, tel)


def check_log(path: Path) -> None:
    """Read a log through once to check it (the same errors as load_log)."""
    scratch = Telemetry()
    load_log(scratch, path)


def read_log(tel: Telemetry, path: Path, speed: float, stop: threading.Event) -> None:
    """Feed a recorded log at speed times its own pace (check it first: check_log)."""
    start_wall, start_log = time.monotonic(), None
    for msg in log_frames(path):
        if stop.is_set():
            return
        start_log = msg.timestamp if start_log is None else start_log
        wait = (msg.timestamp - start_log) / speed - (time.monotonic() - start_wall)
        if wait > 0:
            time.sleep(wait)
        tel.feed(msg)


def read_bus(tel: Telemetry, bus: can.BusABC, stop: threading.Event) -> None:
    """Feed live frames until stop."""
    while not stop.is_set():
        msg = bus.recv(timeout=0.2)
        if msg is not None:
            tel.feed(msg)


def poll_limits(tel: Telemetry, channel: str, interface: str, stop: threading.Event) -> None:
    """S_LIM and u_max over XCP from the running firmware, every 2 s (silently nothing
    when it does not answer: the page then says the limits are unknown)."""
    from host_sim.xcp import master
    while not stop.is_set():
        try:
            with master.Session(channel, interface=interface, timeout=2.0) as s:
                while not stop.is_set():
                    s_lim, u_max = float(s.read("s_lim")), float(s.read("u_max"))
                    u_min = float(s.read("u_min"))
                    with tel.lock:
                        tel.s_lim, tel.u_max, tel.u_min = s_lim, u_max, u_min
                        tel.limits_from = "XCP"
                    stop.wait(2.0)
        except Exception:  # noqa: BLE001 - no firmware (yet), no XCP: try again later
            stop.wait(2.0)


def limits_from_params(tel: Telemetry, path: Path) -> None:
    """S_LIM, the actuator's range and, for a design's file (meta.units), the plant's units,
    of a PARAMS.json."""
    from host_sim.sil import params as params_mod
    p = params_mod.load(path)
    tel.s_lim = float(p["s_lim"])
    tel.u_min, tel.u_max = params_mod.actuator_range(p)
    tel.limits_from = path.name
    meta = p.get("meta")
    units = meta.get("units") if isinstance(meta, dict) else None
    if isinstance(units, dict):
        tel.s_unit, tel.u_unit = str(units["S"]), str(units["input"]["unit"])
        tel.u_name = str(units["input"]["name"])
