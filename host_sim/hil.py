"""Hardware-in-the-loop over SocketCAN: the firmware as its own process, the plant here.

Lockstep: the plant sends a sample (PLANT_TIME with its time + PLANT_X1..Xn), waits for the
FW_ACTUATOR frame that echoes the sample's counter, then integrates one period. The firmware's
tick is driven by the samples, so the run is the SIL run, number for number.
Real time: the firmware is the time master. Its periodic loop sends FW_ACTUATOR and then
FW_SYNC at each tick; on FW_SYNC the plant integrates one period with the command it holds,
samples and answers, and the firmware controls that sample at its next tick (the timing
diagram is in firmware/app.h and README.md). The plant's time is k Ts whatever the wall
clock does, so a run in which every period is controlled is the SIL run; the report counts
the periods that were not, the plant's answer times, the latency from sample to actuator
frame, the firmware's loop lateness and the plant's CPU share.
Every run records the bus (candump .log and .asc) beside the signals.
"""
from __future__ import annotations

import json
import math
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import numpy as np

from . import fastcodec, rt
from . import params as params_mod
from .atomic import output_dir, savefig_atomic, savetxt_atomic, write_text_atomic
from .canbus import (
    FLAG_LOCKSTEP,
    FLAG_RESTART,
    STATUS_BITS,
    Actuator,
    decode_actuator,
    decode_telemetry,
    open_bus,
    status_value,
)
from .disturbance import make_disturbance
from .interrupt import INTERRUPTIONS, signal_name, signals_deferred
from .plant import make_plant
from .reference import make_reference
from .runner import case_params
from .scenario import Case, Scenario

REPO = Path(__file__).resolve().parent.parent
FIRMWARE = REPO / "build" / "host" / "firmware"


class FirmwareNotAnswering(RuntimeError):
    """The firmware did not answer a sample in time."""


def _die_with_parent() -> None:
    """In a child, before exec: receive SIGTERM when the parent dies, however it dies (even by
    SIGKILL), so that no firmware or logger keeps running as an orphan (Linux prctl)."""
    import ctypes
    pr_set_pdeathsig = 1
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)


@dataclass
class Bus:
    """Which CAN bus a HIL run uses: python-can's interface, channel and bitrate."""

    channel: str = "vcan0"
    interface: str = "socketcan"
    bitrate: int | None = None


@dataclass
class HilResult:
    """A HIL run's log, one row per plant period."""

    case: str
    mode: str
    params: dict[str, Any]
    t: np.ndarray
    x: np.ndarray
    yd: np.ndarray
    u: np.ndarray
    status: np.ndarray
    latency_s: np.ndarray          # state frame sent -> matching actuator frame received
    plant_late_s: np.ndarray       # real time: FW_SYNC received -> sample sent, per period
    controlled: np.ndarray | None = None  # real time: the period's sample was controlled
    fw_t: np.ndarray | None = None        # real time: the firmware's clock at the period's
    #                                       FW_SYNC, s since the first (the figures' axis)
    telemetry: list[dict] = field(default_factory=list)
    firmware: dict[str, Any] = field(default_factory=dict)
    lost_sync: int = 0
    bad_sync: int = 0
    plant_cpu: float = 0.0
    rt_settings: dict[str, str] = field(default_factory=dict)
    startup_resends: int = 0
    outages: int = 0
    missed_deadlines: int = 0
    wall_s: float = 0.0
    bus_logs: list[str] = field(default_factory=list)
    steps_planned: int = 0
    interrupted: str | None = None   # the signal's name when a signal ended the run early

    @property
    def stem(self) -> str:
        """File name stem: <case>_<mode>, with '.partial' for an interrupted run."""
        return f"{self.case}_{self.mode}" + (".partial" if self.interrupted else "")

    def s(self) -> np.ndarray:
        """S = e' + lambda e (n = 2) or its order-n form, from the plant's own view."""
        n = self.x.shape[1]
        lam = float(self.params["lambda"])
        e = self.x - self.yd[:, :n]
        from math import comb
        return sum(comb(n - 1, i) * lam**i * e[:, n - 1 - i] for i in range(n))


class Firmware:
    """build/host/firmware as a subprocess."""

    def __init__(self, params_path: Path, channel: str, lockstep: bool, summary: Path,
                 extra: list[str] | None = None) -> None:
        if not FIRMWARE.exists():
            raise FileNotFoundError(f"{FIRMWARE}: not built; run 'make' first")
        self.summary = summary
        summary.unlink(missing_ok=True)
        cmd = [str(FIRMWARE), "-c", channel, "--params", str(params_path), "--summary",
               str(summary), "--quiet"] + (["--lockstep"] if lockstep else []) + (extra or [])
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, preexec_fn=_die_with_parent)

    def stop(self, timeout: float = 10.0) -> dict[str, Any]:
        """SIGINT, wait, and return the summary (with its text in 'stderr')."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            _out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _out, err = self.proc.communicate()
        result: dict[str, Any] = {"exit": self.proc.returncode, "stderr": err}
        if self.summary.exists():
            result.update(json.loads(self.summary.read_text()))
        return result

    def kill(self) -> None:
        """Stop without a summary (to emulate a crash)."""
        self.proc.kill()
        self.proc.wait()


LOG_SUFFIXES = (".log", ".asc", ".blf", ".mf4")


def write_logs(msgs: list[can.Message], stem: Path,
               suffixes: tuple[str, ...] = LOG_SUFFIXES) -> list[str]:
    """The frames as a candump .log, a Vector .asc and .blf, and an ASAM MDF 4 .mf4 (python-can's
    writers; the .mf4 through asammdf, which reads it back with the DBC:
    `MDF(path).extract_bus_logging({"CAN": [(DBC, 0)]})`), or those of suffixes. Each file
    appears whole or not at all (written to a .part first). The .mf4 writer is the slow one:
    about 50 us a frame, 6 s for a 20 s run at 1 kHz."""
    unknown = set(suffixes) - set(LOG_SUFFIXES)
    if unknown:
        raise ValueError(f"log formats {sorted(unknown)}: expected some of {LOG_SUFFIXES}")
    writers: dict[str, Any] = {".log": can.CanutilsLogWriter, ".asc": can.ASCWriter,
                               ".blf": can.BLFWriter}
    if ".mf4" in suffixes:
        from ._defer import mf4
        writers[".mf4"] = mf4().MF4Writer
    paths = []
    for suffix in [x for x in LOG_SUFFIXES if x in suffixes]:
        path = stem.with_suffix(suffix)
        tmp = path.with_name(path.name + ".part")
        with writers[suffix](str(tmp)) as log:
            for m in msgs:
                log.on_message_received(m)
        tmp.replace(path)
        paths.append(str(path))
    return paths


class BusRecorder:
    """Records every frame on the channel in a process of its own (so it never competes with
    the plant for the interpreter): host_sim.canrec on SocketCAN, python-can's logger on other
    interfaces. A candump .log during the run, marked and converted to .asc, .blf and .mf4
    when it stops (write_logs)."""

    def __init__(self, bus: Bus, stem: Path, suffixes: tuple[str, ...] = LOG_SUFFIXES) -> None:
        self.stem = stem
        self.suffixes = tuple(x for x in LOG_SUFFIXES if x in suffixes or x == ".log")
        self.paths = [str(stem.with_suffix(s)) for s in self.suffixes]
        open_bus(bus.channel, bus.interface, bus.bitrate).shutdown()  # a clear error now
        Path(self.paths[0]).unlink(missing_ok=True)
        if bus.interface == "socketcan":  # host_sim.canrec: standard library only, quick
            cmd = [sys.executable, "-m", "host_sim.canrec", bus.channel, self.paths[0]]
        else:
            cmd = [sys.executable, "-m", "can.logger", "--interface", bus.interface,
                   "--channel", bus.channel, "--file_name", self.paths[0]]
            if bus.bitrate is not None:
                cmd += ["--bitrate", str(bus.bitrate)]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     text=True, preexec_fn=_die_with_parent)
        deadline = time.monotonic() + 120.0  # the recorder is up once it has made its file
        while not Path(self.paths[0]).exists():
            if self.proc.poll() is not None:
                err = self.proc.stderr.read() if self.proc.stderr is not None else ""
                raise RuntimeError(f"the bus recorder failed: {err.strip()}")
            if time.monotonic() > deadline:
                self.proc.kill()
                raise RuntimeError(f"the bus recorder ({cmd[2]}) did not start within 120 s; "
                                   "run with --no-bus-log to go without a bus log")
            time.sleep(0.05)

    def close(self) -> None:
        """Stop the logger (SIGINT flushes its file), mark each frame's direction from this
        node's point of view (the plant's: its own frames Tx, the firmware's Rx, by the
        DBC's senders), and write the .log again with the .asc, .blf and .mf4 copies."""
        died = self.proc.poll()  # the logger must still be running: else the log is short
        if died is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if died is not None:
            err = self.proc.stderr.read() if self.proc.stderr is not None else ""
            raise RuntimeError(f"the bus recorder stopped during the run (exit {died}); "
                               f"{self.paths[0]} is incomplete: {err.strip()[-500:]}")
        msgs = [mark_direction(m) for m in can.LogReader(self.paths[0])]
        self.paths = write_logs(msgs, self.stem, self.suffixes)


_SENDERS: dict[int, list[str]] | None = None


def mark_direction(msg: can.Message, node: str = "PLANT") -> can.Message:
    """msg with is_rx False when node sends its id (the DBC's senders), True otherwise."""
    global _SENDERS  # noqa: PLW0603
    if _SENDERS is None:
        from .canbus import database
        _SENDERS = {m.frame_id: list(m.senders) for m in database().messages}
    msg.is_rx = node not in _SENDERS.get(msg.arbitration_id, [])
    return msg


class BusPlant:
    """The scenario's plant, talking to the firmware over the bus."""

    def __init__(self, scenario: Scenario, case: Case, params: dict[str, Any],
                 bus: Bus | str) -> None:
        bus = Bus(bus) if isinstance(bus, str) else bus
        self.scenario, self.case, self.params = scenario, case, params
        self.plant, _ = make_plant(scenario.plant)
        self.n = self.plant.order
        self.ref = make_reference(scenario.reference)
        self.dist = make_disturbance(scenario.disturbance, case.pulses)
        self.ts = float(params["ts_s"])
        self.ts_us = int(round(self.ts * 1e6))
        self.bus = open_bus(bus.channel, bus.interface, bus.bitrate)
        self.telemetry: list[dict] = []
        self.outages = 0
        self.bad_sync = 0      # FW_SYNC frames with a bad CRC
        self.lost_sync = 0     # FW_SYNC counters skipped (periods the plant never saw)
        self.plant_cpu = 0.0   # real time: the plant's CPU time / wall time
        self.rt_settings: dict[str, str] = {}
        self.startup_resends = 0  # real time: sample 0 sent again before the first answer
        self._enc = fastcodec.SampleEncoder(self.n)
        self._io: tuple[Any, Any] | None = None  # (send, recv) on the socket, made once
        self._raw_tlm: list[tuple[float, int, bytes]] = []

    def close(self) -> None:
        """Release the bus."""
        self.bus.shutdown()

    def _note(self, msg: can.Message) -> Actuator | None:
        act = decode_actuator(msg)
        if act is None:
            tlm = decode_telemetry(msg)
            if tlm is not None:
                self.telemetry.append({"t": msg.timestamp, "name": tlm[0], **tlm[1]})
        return act

    def wait_for_firmware(self, timeout_s: float = 10.0) -> None:
        """Wait for any FW_ACTUATOR frame (the firmware's heartbeat) before the first sample."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            msg = self.bus.recv(timeout=0.1)
            if msg is not None and self._note(msg) is not None:
                return
        raise FirmwareNotAnswering(f"no FW_ACTUATOR frame within {timeout_s:g} s: is the "
                                   "firmware running on this channel?")

    def send_sample(self, counter: int, t_us: int, x: list[float], flags: int) -> float:
        """Send one sample (the fast codec, straight on the socket); returns the send time
        (time.perf_counter, the clock of the received frames' times)."""
        if self._io is None:
            self._io = self._raw()
        send = self._io[0]
        for fid, data in self._enc.frames(counter, t_us, x, flags):
            send(fid, data)
        return time.perf_counter()

    def _decode_telemetry(self, raw: list[tuple[float, int, bytes]],
                          t0_us: int = 0) -> None:
        """Telemetry frames kept raw in the loops, decoded after the run. Each group ends
        with FW_TLM_TIME; its TimeUs (unwrapped, minus t0_us) places the group's frames on
        the firmware's clock as "fw_t", in s: real time, the firmware's clock since the
        run's first FW_SYNC; lockstep, the controller's clock, which is plant time."""
        by_id = {m.frame_id: m for m in fastcodec.layouts().values()}
        time_id = fastcodec.layouts()["FW_TLM_TIME"].frame_id
        group: list[dict[str, Any]] = []
        epoch, last = 0, -1
        for t_rx, fid, data in raw:
            m = by_id.get(fid)
            if m is None or len(data) != 8:
                continue
            values = m.decode(data)
            item: dict[str, Any] = {"t": t_rx, "name": m.name, **values}
            self.telemetry.append(item)
            group.append(item)
            if fid == time_id:
                us = int(values["TimeUs"])
                if last >= 0 and us < last:
                    epoch += 1 << 32
                last = us
                for g in group:
                    g["fw_t"] = (epoch + us - t0_us) * 1e-6
                group = []
        for g in group:  # a group cut short by the end of the run
            g["fw_t"] = math.nan

    def run_lockstep(self, steps: int | None = None, answer_timeout_s: float = 2.0,
                     max_outage_s: float = 30.0, progress: bool = False,
                     on_step=None) -> HilResult:
        """Lockstep run; a missing answer is resent under a new counter until max_outage_s."""
        steps = steps or int(round(self.scenario.duration_s / self.ts))
        n = self.n
        x = [float(v) for v in self.scenario.plant.get("x0", [0.0] * n)]
        log = _Log(steps, n)
        counter = 0
        start = time.perf_counter()
        try:
            self._lockstep_loop(steps, x, log, counter, answer_timeout_s, max_outage_s,
                                progress, on_step)
        except INTERRUPTIONS as exc:
            log.interrupted = signal_name(exc)
        wall = time.perf_counter() - start
        self._decode_telemetry(self._raw_tlm)
        return log.result(self, "lockstep", wall)

    def _lockstep_loop(self, steps: int, x: list[float], log: _Log, counter: int,
                       answer_timeout_s: float, max_outage_s: float, progress: bool,
                       on_step) -> None:
        n = self.n
        for k in range(steps):
            t = k * self.ts
            if on_step is not None:
                on_step(self, k)
            act, sent = None, 0.0
            xm = self.dist.measured(x)  # once per period, resent as it is
            outage_end = time.monotonic() + max_outage_s
            while act is None:
                counter = (counter + 1) & 0xFF
                flags = FLAG_LOCKSTEP | (FLAG_RESTART if k == 0 else 0)
                sent = self.send_sample(counter, k * self.ts_us, xm, flags)
                act = self._await_echo(counter, answer_timeout_s)
                if act is None:
                    self.outages += 1
                    if time.monotonic() > outage_end:
                        raise FirmwareNotAnswering(
                            f"the firmware did not answer sample {k} (t = {t:.3f} s) for "
                            f"{max_outage_s:g} s")
                    print(f"  hil: no answer to sample {k} within {answer_timeout_s:g} s; "
                          "resending", file=sys.stderr)
            log.add(k, t, x, self.ref.derivatives(t, n), act, act.timestamp - sent)
            self.dist.begin_period(k)
            x = self.plant.step(x, act.u, t, self.ts, self.scenario.substeps, self.dist)
            if progress and (k + 1) % max(steps // 10, 1) == 0:
                print(f"  hil lockstep {self.case.name}: {100 * (k + 1) // steps}%",
                      file=sys.stderr, flush=True)

    def _await_echo(self, counter: int, timeout_s: float) -> Actuator | None:
        if self._io is None:
            self._io = self._raw()
        recv = self._io[1]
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
                self._raw_tlm.append((t_rx, fid, data))
        return None

    def _raw(self) -> tuple[Any, Any]:
        """send(id, payload) and recv(wait) -> (id, payload, perf_counter time) | None, where
        wait is False (poll) or True (up to 1 s): straight on python-can's SocketCAN socket
        where there is one (one syscall a frame, no Message objects), else through
        python-can."""
        sock = getattr(self.bus, "socket", None)
        if sock is not None:
            frame = struct.Struct("=IB3x8s")
            sock.settimeout(None)  # blocking, with the kernel's own 1 s receive time-out
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("ll", 1, 0))

            def send(fid: int, data: bytes) -> None:
                sock.send(frame.pack(fid, 8, data))

            def recv(wait: bool) -> tuple[int, bytes, float] | None:
                try:
                    raw = sock.recv(16, 0 if wait else socket.MSG_DONTWAIT)
                except (BlockingIOError, TimeoutError):
                    return None
                fid, dlc, data = frame.unpack(raw)
                if fid & 0xE0000000:  # error, remote or extended frame: not the protocol's
                    return (-1, b"", time.perf_counter())
                return fid, data[:dlc], time.perf_counter()
            return send, recv

        def send_can(fid: int, data: bytes) -> None:
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

        def recv_can(wait: bool) -> tuple[int, bytes, float] | None:
            msg = self.bus.recv(timeout=1.0 if wait else 0.0)
            if msg is None:
                return None
            if msg.is_error_frame or msg.is_extended_id or msg.is_remote_frame:
                return (-1, b"", time.perf_counter())
            return msg.arbitration_id, bytes(msg.data), time.perf_counter()
        return send_can, recv_can

    def run_realtime(self, steps: int | None = None, progress: bool = False,
                     plant_rt: bool = True, rate_hz: float | None = None) -> HilResult:
        """Real time on the firmware's clock: on each FW_SYNC the plant advances one period
        with the command it holds (FW_ACTUATOR, sent just before the SYNC), samples and
        answers; the firmware controls that sample at its next tick (firmware/app.h has the
        timing diagram). The plant runs with host_sim.rt's settings where permitted."""
        steps = steps or int(round(self.scenario.duration_s / self.ts))
        n, ts = self.n, self.ts
        x = [float(v) for v in self.scenario.plant.get("x0", [0.0] * n)]
        log = _Log(steps, n)
        lay = fastcodec.layouts()
        sync_l, act_l = lay["FW_SYNC"], lay["FW_ACTUATOR"]
        enc = self._enc
        if self._io is None:
            self._io = self._raw()
        send, recv = self._io
        u, status, echo = float(self.params["u_safe"]), 0, -1
        k, sent_counter, act_at = 0, -1, math.nan
        sent_at = [math.nan] * 256   # when each counter's sample went out
        started = False              # the firmware has answered the first sample
        attempts, max_attempts = 0, max(100, int(round(1.0 / ts)))  # start-up: up to ~1 s
        xm: list[float] = []
        xm_k = -1
        last_sync, fw_epoch, fw_last, fw_first = -1, 0, -1, -1
        raw_tlm: list[tuple[float, int, bytes]] = []
        self.plant.step(list(x), 0.0, 0.0, ts, self.scenario.substeps)  # warm the paths up
        self.ref.derivatives(0.0, n)
        while recv(False) is not None:  # SYNCs queued while the plant started are stale
            pass
        start, cpu0 = time.perf_counter(), time.process_time()
        every = max(steps // 10, 1)
        with (rt.realtime() if plant_rt else rt.none()) as got:
            self.rt_settings = got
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
                        self.bad_sync += 1
                        continue
                    sv = sync_l.decode(data)
                    c, fw_us = int(sv["Counter"]), int(sv["TimeUs"])
                    if last_sync >= 0 and (c - last_sync) & 0xFF != 1:
                        self.lost_sync += ((c - last_sync) & 0xFF) - 1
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
                        ok = echo == sent_counter
                        log.add(k - 1, t, x, self.ref.derivatives(t, n), None,
                                act_at - sent_at[echo] if echo >= 0 else math.nan, u=u,
                                status=status, late=log.late[k - 1])
                        log.controlled[k - 1] = ok
                        self.dist.begin_period(k - 1)
                        x = self.plant.step(x, u, t, ts, self.scenario.substeps, self.dist)
                    if k == steps:
                        break
                    if k == 0:  # the run's clock starts at the sample it sends now
                        fw_first = fw_now
                    log.fw_t[k], log.sync_rx[k] = (fw_now - fw_first) * 1e-6, t_rx
                    sent_counter = (sent_counter + 1) & 0xFF
                    if xm_k != k:  # the measurement noise is drawn once a period
                        xm, xm_k = self.dist.measured(x), k
                    for fid2, d2 in enc.frames(sent_counter, k * self.ts_us, xm,
                                               FLAG_RESTART if k == 0 else 0):
                        send(fid2, d2)
                    sent_at[sent_counter] = time.perf_counter()
                    log.late[k] = sent_at[sent_counter] - t_rx  # the plant's answer time
                    k += 1
                    if progress and k % every == 0:
                        print(f"  hil real time {self.case.name}: {100 * k // steps}%",
                              file=sys.stderr, flush=True)
            except INTERRUPTIONS as exc:
                log.interrupted = signal_name(exc)
        wall = time.perf_counter() - start
        self.plant_cpu = (time.process_time() - cpu0) / wall if wall > 0 else 0.0
        self._decode_telemetry(raw_tlm, fw_first if fw_first >= 0 else 0)
        self.startup_resends = attempts
        res = log.result(self, "realtime", wall)
        period = 1.0 / rate_hz if rate_hz else ts  # the firmware's tick: the plant's deadline
        res.missed_deadlines = int(np.sum(res.plant_late_s > period))
        return res


class _Log:
    def __init__(self, steps: int, n: int) -> None:
        self.t = np.zeros(steps)
        self.x = np.zeros((steps, n))
        self.yd = np.zeros((steps, n + 1))
        self.u = np.zeros(steps)
        self.status = np.zeros(steps, dtype=int)
        self.lat = np.full(steps, np.nan)
        self.late = np.zeros(steps)
        self.controlled = np.ones(steps, dtype=bool)  # real time: the firmware answered it
        self.fw_t = np.full(steps, np.nan)           # real time: firmware clock at its SYNC
        self.sync_rx = np.full(steps, np.nan)        # real time: when that SYNC arrived
        self.k = 0
        self.steps = steps
        self.interrupted: str | None = None

    def add(self, k: int, t: float, x: list[float], yd: list[float], act: Actuator | None,
            latency: float, u: float = 0.0, status: int = 0, late: float = 0.0) -> None:
        self.t[k], self.x[k], self.yd[k] = t, x, yd
        self.u[k] = act.u if act is not None else u
        self.status[k] = act.status if act is not None else status
        self.lat[k] = latency
        self.late[k] = late
        self.k = k + 1

    def result(self, plant: BusPlant, mode: str, wall: float) -> HilResult:
        k = self.k
        return HilResult(case=plant.case.name, mode=mode, params=plant.params, t=self.t[:k],
                         x=self.x[:k], yd=self.yd[:k], u=self.u[:k], status=self.status[:k],
                         latency_s=self.lat[:k], plant_late_s=self.late[:k],
                         controlled=self.controlled[:k] if mode == "realtime" else None,
                         fw_t=self.fw_t[:k] if mode == "realtime" else None,
                         telemetry=plant.telemetry, outages=plant.outages, wall_s=wall,
                         lost_sync=plant.lost_sync, bad_sync=plant.bad_sync,
                         plant_cpu=plant.plant_cpu, rt_settings=dict(plant.rt_settings),
                         startup_resends=plant.startup_resends,
                         steps_planned=self.steps, interrupted=self.interrupted)


def run_hil(scenario: Scenario, case: Case, bus: Bus | str, mode: str, out: Path,
            params: dict[str, Any] | None = None, steps: int | None = None,
            progress: bool = False, rate_hz: float | None = None,
            record: bool = True, plant_rt: bool = True,
            firmware_args: list[str] | None = None,
            log_formats: tuple[str, ...] = LOG_SUFFIXES, cpu: int | None = None,
            spin_us: int = 0) -> HilResult:
    """Start the firmware, run the plant over the bus, stop the firmware, save everything.

    A signal (SIGINT, SIGTERM, SIGHUP while host_sim.interrupt.signals_interrupt() is active)
    ends the run early: the firmware and the bus logger are stopped all the same (the
    firmware writes its summary), and the partial result is saved as <case>_<mode>.partial.*
    with result.interrupted set. The children also die with this process if it is killed.
    firmware_args are passed on to build/host/firmware (for example its --xcp-* options);
    log_formats chooses the bus logs besides the .log (write_logs). cpu pins this process (the
    plant) for the run and the firmware (--cpu) to that CPU; spin_us is the firmware's
    --spin-us in real time. Both are recorded with the plant's real-time settings."""
    bus = Bus(bus) if isinstance(bus, str) else bus
    if bus.interface != "socketcan":
        raise ValueError(f"-i {bus.interface}: host_sim hil starts build/host/firmware, which "
                         "speaks SocketCAN only; use -i socketcan")
    affinity = os.sched_getaffinity(0)
    if cpu is not None and cpu not in affinity:
        raise ValueError(f"--cpu {cpu}: not a CPU this process may use (allowed: "
                         f"{','.join(str(c) for c in sorted(affinity))})")
    out = output_dir(out)
    p = case_params(scenario, case, params)
    p_path = out / f"{case.name}_{mode}_params.json"
    params_mod.save(p, p_path)
    recorder = BusRecorder(bus, out / f"{case.name}_{mode}_bus", log_formats) if record else None
    fw: Firmware | None = None
    plant: BusPlant | None = None
    res: HilResult | None = None
    try:
        extra = (["--rate", f"{rate_hz:g}"] if rate_hz and mode == "realtime" else []) + \
            (["--cpu", str(cpu)] if cpu is not None else []) + \
            (["--spin-us", str(spin_us)] if spin_us and mode == "realtime" else []) + \
            list(firmware_args or [])
        if cpu is not None:
            os.sched_setaffinity(0, {cpu})
        fw = Firmware(p_path, bus.channel, mode == "lockstep",
                      out / f"{case.name}_{mode}_fw.json", extra=extra)
        plant = BusPlant(scenario, case, p, bus)
        plant.wait_for_firmware()
        res = (plant.run_lockstep(steps, progress=progress) if mode == "lockstep"
               else plant.run_realtime(steps, progress=progress, plant_rt=plant_rt,
                                       rate_hz=rate_hz))
    finally:
        with signals_deferred():  # the clean-up finishes whatever arrives meanwhile
            os.sched_setaffinity(0, affinity)
            if plant is not None:
                plant.close()
            res_fw = fw.stop() if fw is not None else {}
            if recorder is not None:
                recorder.close()
            if res is not None:
                res.firmware = res_fw
                res.rt_settings["CPU"] = (f"plant and firmware on CPU {cpu} only"
                                          if cpu is not None else "any (not pinned)")
                if mode == "realtime":
                    res.rt_settings["firmware spin"] = (
                        f"busy-waits the last {spin_us} us before each tick" if spin_us
                        else "off (sleeps to each tick)")
                res.bus_logs = recorder.paths if recorder is not None else []
                save_result(res, out)
    assert res is not None
    return res


def where_measured() -> str:
    """Where this process runs: the emulated kernel of tools/vm/run-in-vm.sh, or this host."""
    import os
    import platform
    if os.environ.get("RBFCTL_TRANSPORT") == "canshim":
        return (f"canshim: CAN_RAW sockets mapped onto AF_UNIX datagrams in a private network "
                f"namespace, host kernel Linux {platform.release()} (a timing instrument, not "
                "CAN)")
    if os.environ.get("RBFCTL_IN_VM"):
        return f"vcan in an emulated kernel (qemu tcg, Linux {platform.release()})"
    return f"vcan on the host kernel (Linux {platform.release()})"


def plot_result(r: HilResult, out: Path) -> Path:
    """S against S_LIM, tracking, command and the g estimate (from telemetry) of a HIL run.
    Real time: on the firmware's clock (FW_SYNC), with the periods whose sample was not
    controlled marked; lockstep: on the plant's time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s_lim = float(r.params["s_lim"])
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    from .plots import draw_s_lim
    realtime = r.fw_t is not None and r.controlled is not None
    t = r.fw_t if realtime and r.fw_t is not None else r.t
    axes[0].plot(t, r.s(), lw=0.9, label="S")
    draw_s_lim(axes[0], s_lim)
    axes[0].set_ylabel("S (plant side)")
    axes[0].set_title(f"HIL {r.mode}, {r.case}: {r.firmware.get('where', where_measured())}")
    axes[1].plot(t, r.x[:, 0], lw=0.9, label="x1")
    axes[1].plot(t, r.yd[:, 0], lw=0.9, ls="--", label="y_d")
    axes[2].plot(t, r.u, lw=0.8, label="u")
    axes[2].set_ylabel("u (FW_ACTUATOR)")
    if realtime and r.controlled is not None and np.any(~r.controlled):
        miss = t[~r.controlled]
        for ax in axes[:3]:
            ax.plot(miss, np.full(miss.shape, ax.get_ylim()[0]), "|", color="r", ms=8,
                    label=f"not controlled ({miss.size} periods)")
    for ax in axes[:3]:
        ax.legend(fontsize=8, loc="upper right")
    tg = [(m.get("fw_t", math.nan), m["Value"]) for m in r.telemetry
          if m["name"] == "FW_TLM_THETA" and m.get("Net") == 1 and m.get("Index") == 0]
    if tg:  # placed by FW_TLM_TIME, on the axis the rest is drawn on
        axes[3].plot([a for a, _ in tg], [b for _, b in tg], ".", ms=2, label="theta_g")
        axes[3].legend(fontsize=8, loc="upper right")
    axes[3].set_ylabel("theta_g (FW_TLM_THETA)")
    axes[3].set_xlabel("t [s], the firmware's clock (FW_SYNC, FW_TLM_TIME)" if realtime else
                       "t [s], plant time (telemetry placed by FW_TLM_TIME)")
    fig.tight_layout()
    path = out / f"{r.stem}.png"
    savefig_atomic(fig, path, dpi=100)
    plt.close(fig)
    return path


def save_result(r: HilResult, out: Path) -> None:
    """Write the signals CSV and a JSON summary of a HIL run."""
    n = r.x.shape[1]
    header = (["t"] + [f"x{i + 1}" for i in range(n)] + [f"yd{i}" for i in range(n + 1)]
              + ["u", "status", "latency_s", "plant_late_s", "fw_t", "controlled"])
    nan = np.full(len(r.t), np.nan)
    data = np.column_stack([r.t, r.x, r.yd, r.u, r.status, r.latency_s, r.plant_late_s,
                            r.fw_t if r.fw_t is not None else nan,
                            r.controlled if r.controlled is not None else nan])
    savetxt_atomic(out / f"{r.stem}.csv", data, delimiter=",", header=",".join(header),
                   comments="", fmt="%.9g")
    write_text_atomic(out / f"{r.stem}.json", json.dumps(summary(r), indent=1) + "\n")
    if len(r.t):
        plot_result(r, out)


def summary(r: HilResult) -> dict[str, Any]:
    """Figures of a HIL run."""
    lat = r.latency_s[np.isfinite(r.latency_s)]
    s = r.s()
    s_lim = float(r.params["s_lim"])
    after = r.t >= (min(2.0, 0.5 * float(r.t[-1])) if len(r.t) else 0.0)
    return {
        "case": r.case, "mode": r.mode, "where": where_measured(), "steps": int(len(r.t)),
        "steps_planned": r.steps_planned, "interrupted_by": r.interrupted,
        "wall_s": r.wall_s,
        "round_trips_per_s": len(r.t) / r.wall_s if r.wall_s > 0 else None,
        "rms_S": float(np.sqrt(np.mean(s[after] ** 2))) if np.any(after) else None,
        "peak_abs_S": float(np.max(np.abs(s[after]))) if np.any(after) else None,
        "above_s_lim_by": (max(float(np.max(np.abs(s[after]))) - s_lim, 0.0)
                           if np.any(after) else None),
        "latency_ms": ({"p50": float(np.percentile(lat, 50) * 1e3),
                        "p99": float(np.percentile(lat, 99) * 1e3),
                        "max": float(np.max(lat) * 1e3)} if lat.size else None),
        "plant_late_ms": {"p50": float(np.percentile(r.plant_late_s, 50) * 1e3),
                          "p99": float(np.percentile(r.plant_late_s, 99) * 1e3),
                          "max": float(np.max(r.plant_late_s) * 1e3)} if len(r.t) else None,
        "plant_missed_deadlines": r.missed_deadlines, "outages": r.outages,
        "controlled_periods": (int(np.sum(r.controlled)) if r.controlled is not None
                               else None),
        "uncontrolled_periods_after_start": (
            int(np.sum(~r.controlled[1:])) if r.controlled is not None and len(r.t) > 1
            else None),
        "stale_faults_in_run": (int(np.sum(np.diff((r.status & STATUS_BITS["stale"]) > 0,
                                                   prepend=False) > 0))
                                if len(r.t) else 0),
        "lost_sync": r.lost_sync, "bad_sync": r.bad_sync,
        "startup_resends": r.startup_resends,
        "plant_cpu_percent": 100.0 * r.plant_cpu, "plant_rt_settings": r.rt_settings,
        "telemetry_frames": len(r.telemetry),
        "firmware": {k: v for k, v in r.firmware.items() if k != "stderr"},
        "bus_logs": r.bus_logs,
    }
