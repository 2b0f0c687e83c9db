"""HIL's processes: the firmware dying and coming back, a missing interface, and signals to
host_sim hil, which must stop every child and keep the partial run."""
from __future__ import annotations

import subprocess
import time

from conftest import CHANNEL, REPO
from host_sim.bus import hil
from host_sim.bus.firmware import FIRMWARE, Firmware
from host_sim.sil import params as params_mod
from host_sim.sil.runner import case_params


def test_firmware_restart_is_reported_and_survived(short_pulse_scenario, tmp_path) -> None:
    """The firmware dies mid-run and a new one starts: the plant reports the outage and
    finishes the run."""
    sc = short_pulse_scenario
    case = sc.case("adapt")
    p = case_params(sc, case)
    p_path = tmp_path / "p.json"
    params_mod.save(p, p_path)
    fw = [Firmware(p_path, CHANNEL, True, tmp_path / "fw0.json")]
    plant = hil.BusPlant(sc, case, p, CHANNEL)

    def on_step(pl, k):  # kill the firmware at step 100, start a new one
        if k == 100:
            fw[0].kill()
            fw.append(Firmware(p_path, CHANNEL, True, tmp_path / "fw1.json"))
    try:
        plant.wait_for_firmware()
        r = plant.run_lockstep(steps=200, answer_timeout_s=0.5, on_step=on_step)
    finally:
        plant.close()
        summary = fw[-1].stop()
    assert len(r.t) == 200
    assert r.outages >= 1
    assert summary["controlled"] >= 99


def test_missing_interface_says_how_to_create_it(tmp_path) -> None:
    proc = subprocess.run([str(FIRMWARE), "--can", "nosuch0", "--params",
                           str(REPO / "host_sim" / "scenarios" / "paper_params.json")],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 3
    assert "ip link add dev nosuch0 type vcan" in proc.stderr
    proc = subprocess.run([str(REPO / ".venv" / "bin" / "python"), "-m", "host_sim", "hil",
                           "--channel", "nosuch0", "--steps", "5", "--out", str(tmp_path)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2
    assert "ip link add dev nosuch0 type vcan" in proc.stderr
    assert "measured on" not in proc.stdout  # nothing was measured


def _children(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children") as f:
        return [int(c) for c in f.read().split()]


def _gone(pid: int, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split(")")[-1].split()[0] == "Z":
                    return True  # exited; only its parent's wait is missing
        except FileNotFoundError:
            return True
        time.sleep(0.1)
    return False


def _start_hil(tmp_path) -> tuple[subprocess.Popen, list[int], list[str]]:
    """host_sim hil in lockstep, long enough to be interrupted; returns it, its children
    (the firmware and the bus logger) and its stderr lines (read by a thread) once the
    lockstep loop has reported progress, i.e. the run is really under way."""
    import threading
    proc = subprocess.Popen([str(REPO / ".venv" / "bin" / "python"), "-m", "host_sim", "hil",
                             "-c", CHANNEL, "--mode", "lockstep", "--steps", "4000", "--out",
                             str(tmp_path)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    lines: list[str] = []
    assert proc.stderr is not None
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")),
                              daemon=True)
    reader.start()
    end = time.monotonic() + 180
    while time.monotonic() < end and not any("lockstep adapt_sw: 10%" in ln for ln in lines):
        time.sleep(0.1)
    kids = _children(proc.pid)
    assert len(kids) == 2, (kids, lines)
    return proc, kids, lines


def test_sigterm_to_hil_stops_every_child_and_keeps_the_partial_run(tmp_path) -> None:
    """kill (SIGTERM) used to orphan the firmware and the logger, still transmitting, and
    left no fw.json."""
    import json
    import signal
    proc, kids, lines = _start_hil(tmp_path)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=120)
    time.sleep(0.5)  # the reader thread drains the pipe
    err = "".join(lines)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "interrupted by SIGTERM at step" in err
    assert all(_gone(k, 10.0) for k in kids)
    fw = json.loads((tmp_path / "adapt_sw_lockstep_fw.json").read_text())
    assert fw["why"] == "SIGINT" and fw["controlled"] > 0
    partial = json.loads((tmp_path / "adapt_sw_lockstep.partial.json").read_text())
    assert partial["interrupted_by"] == "SIGTERM" and 0 < partial["steps"] < 4000
    assert (tmp_path / "adapt_sw_lockstep_bus.asc").exists()


def test_children_die_with_a_killed_hil(tmp_path) -> None:
    """Even SIGKILL, which no handler sees, leaves no orphan: the children get SIGTERM."""
    import signal
    proc, kids, _lines = _start_hil(tmp_path)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert all(_gone(k, 15.0) for k in kids)
