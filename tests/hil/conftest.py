"""Fixtures for the HIL tests. They need a SocketCAN channel (RBFCTL_CAN, default vcan0):
`make test-hil` runs them where vcan0 exists, in an emulated kernel if this one has none."""
from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# A runner may start the tests with SIGINT ignored (an asynchronous job of a shell without job
# control, as `nohup make test &` is). An ignored signal stays ignored across exec, so every
# child a test interrupts with SIGINT would ignore it and the test would fail for the runner's
# sake; a handled signal is reset to the default at exec, as a terminal's child has it.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from host_sim.bus import protocol  # noqa: E402
from host_sim.bus.channel import open_bus  # noqa: E402
from host_sim.bus.firmware import Firmware  # noqa: E402
from host_sim.sil import scenario as scenario_mod  # noqa: E402
from host_sim.sil.runner import case_params  # noqa: E402

CHANNEL = os.environ.get("RBFCTL_CAN", "vcan0")

# The tests' time-outs are sized from measured progress, not constants: pace() times a fixed
# piece of Python work (best of 3) against what it takes on one unloaded native core here
# (PACE_REF_S, measured at 0.045 s; 0.04 s taken), so that in the emulated kernel (about 60
# times slower) or on a machine with both cores busy (2 to 3 times) each wait grows with the
# slowness measured when the rig starts, and never shrinks below its native value.
PACE_REF_S = 0.04


def _work() -> float:
    t = time.perf_counter()
    s = 0
    for i in range(300_000):
        s += i * i % 7
    return time.perf_counter() - t


_PACE: list[float] = []


def pace() -> float:
    """How many times slower than an unloaded native core this machine runs Python (at
    least 1): the factor the HIL tests' time-outs are multiplied by. Measured once per test
    session (best of 3: about 7 s of the emulated kernel's time, each rig paid it)."""
    if not _PACE:
        _PACE.append(max(1.0, min(_work() for _ in range(3)) / PACE_REF_S))
    return _PACE[0]


def _channel_exists(name: str) -> bool:
    return subprocess.run(["ip", "link", "show", name], capture_output=True).returncode == 0


@pytest.fixture(scope="session", autouse=True)
def channel() -> str:
    """The CAN channel; a clear failure (not a skip) when it is missing."""
    subprocess.run(["make", "-s", "-C", str(REPO), "all"], check=True, stdout=subprocess.DEVNULL)
    if os.environ.get("RBFCTL_TRANSPORT") == "canshim":
        return CHANNEL  # the CAN-socket stand-in (tools/canshim) serves every channel name
    if not _channel_exists(CHANNEL):
        pytest.fail(f"SocketCAN interface {CHANNEL} missing: run these tests with "
                    "'make test-hil' (tools/with-vcan.sh), which provides one", pytrace=False)
    return CHANNEL


@pytest.fixture(scope="session")
def paper() -> scenario_mod.Scenario:
    return scenario_mod.load(REPO / "host_sim" / "scenarios" / "paper.toml")


class Rig:
    """A firmware process in lockstep plus a raw bus to talk to it frame by frame."""

    def __init__(self, paper: scenario_mod.Scenario, tmp: Path, lockstep: bool = True,
                 extra: list[str] | None = None, app: dict | None = None) -> None:
        self.params = case_params(paper, paper.case("adapt"))
        if app:
            self.params["app"] = app
        self.tmp = tmp
        self.p_path = tmp / "params.json"
        self.p_path.write_text(__import__("json").dumps(self.params))
        self.bus = open_bus(CHANNEL)
        self.fw = Firmware(self.p_path, CHANNEL, lockstep, tmp / "fw.json", extra)
        self.counter = 0
        self.t_us = 0
        self.pace = pace()  # measured now, while this rig's firmware starts
        self.wait_heartbeat()

    def wait_heartbeat(self, timeout: float = 20.0) -> protocol.Actuator:
        """The firmware's first FW_ACTUATOR, within timeout native seconds (times the pace)."""
        end = time.monotonic() + timeout * self.pace
        while time.monotonic() < end:
            act = protocol.decode_actuator(self.bus.recv(timeout=0.2) or _none())
            if act is not None:
                return act
        raise AssertionError("the firmware sent no FW_ACTUATOR heartbeat")

    def sample(self, x=(0.0, 0.0), counter: int | None = None, flags: int = 0,
               t_us: int | None = None) -> int:
        if counter is None:
            self.counter = (self.counter + 1) & 0xFF
            counter = self.counter
        if t_us is None:
            self.t_us += 1000
            t_us = self.t_us
        for f in protocol.sample_frames(counter, t_us, list(x), flags | protocol.FLAG_LOCKSTEP):
            self.bus.send(f)
        return counter

    def answer(self, counter: int, timeout: float = 3.0,
               scaled: bool = True) -> protocol.Actuator | None:
        """The FW_ACTUATOR echoing counter, or None if none comes within timeout native
        seconds, times the rig's pace (scaled=False: timeout as it is, for a wait that
        expects none: at the emulated kernel's pace 0.5 s grew to 30 s each; the counts
        at the run's end say whether a refused sample was controlled after all)."""
        end = time.monotonic() + timeout * (self.pace if scaled else 1.0)
        while time.monotonic() < end:
            msg = self.bus.recv(timeout=max(end - time.monotonic(), 0.0))
            act = protocol.decode_actuator(msg) if msg is not None else None
            if act is not None and act.echo == counter and not act.has("stale"):
                return act
        return None

    def drain(self, seconds: float) -> list[protocol.Actuator]:
        out = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            msg = self.bus.recv(timeout=0.05)
            act = protocol.decode_actuator(msg) if msg is not None else None
            if act is not None:
                out.append(act)
        return out

    def send_raw(self, frame_id: int, data: bytes) -> None:
        import can
        self.bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))

    def stop(self) -> dict:
        res = self.fw.stop()
        self.bus.shutdown()
        return res


def _none():
    import can
    return can.Message(arbitration_id=0x7FF, data=b"")


@pytest.fixture()
def rig(paper, tmp_path):
    r = Rig(paper, tmp_path)
    yield r
    if r.fw.proc.poll() is None:
        r.stop()


@pytest.fixture()
def make_rig(paper, tmp_path):
    made = []

    def factory(**kw) -> Rig:
        sub = tmp_path / f"rig{len(made)}"
        sub.mkdir()
        r = Rig(paper, sub, **kw)
        made.append(r)
        return r
    yield factory
    for r in made:
        if r.fw.proc.poll() is None:
            r.stop()


@pytest.fixture()
def short_pulse_scenario(paper):
    """The paper scenario cut to 0.8 s with the switching pulse moved to 0.2-0.6 s."""
    sc = copy.deepcopy(paper)
    sc.duration_s = 0.8
    case = sc.case("pulse_fixed_sw")
    case.pulses = [{"start_s": 0.2, "end_s": 0.6, "amplitude": 60.0, "rise_s": 0.05}]
    return sc
