"""The emulated kernel's signal path (tools/vm/run-in-vm.sh): Ctrl-C to the script once the
command inside has started reaches the command (not qemu), which writes its partial result
and exits 130; the script exits 130 too, prints none of the kernel's shutdown lines, and
leaves no qemu behind. One boot, a few minutes under tcg.

The command is a small Python program that does what `host_sim hil` does on SIGINT (keep
what it has, say so, exit 130): hil's own partial path is tested where it runs at full speed
(tests/hil: SIGTERM to a hil run leaves <case>.partial.*, exit 143); what this test adds is
that the signal gets into the VM to the command at all."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

PROGRAM = r"""
import os, sys, time
out = sys.argv[1]
print("command: started", flush=True)
try:
    n = 0
    while True:
        n += 1
        time.sleep(0.5)
except KeyboardInterrupt:
    with open(out + ".partial", "w") as f:
        f.write(f"stopped by SIGINT after {n} ticks\n")
    print("command: interrupted, partial result written", flush=True)
    sys.exit(130)
"""


def _qemus() -> set[int]:
    pids = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if (d / "comm").read_text().strip().startswith("qemu-system"):
                    pids.add(int(d.name))
            except OSError:
                pass
    return pids


def _stop_qemus(before: set[int]) -> None:
    """Whatever qemu a failed test left (it dies with run-in-vm.sh; this is the backstop)."""
    for pid in _qemus() - before:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_ctrl_c_reaches_the_command_in_the_vm(tmp_path: Path) -> None:
    """SIGINT to run-in-vm.sh's process group (as a terminal sends it) after the command
    printed its first line: exit 130, the partial file written inside, the command's output
    shown, no 'reboot: Power down', no qemu left."""
    before = _qemus()
    prog = tmp_path / "prog.py"
    prog.write_text(PROGRAM)
    result = tmp_path / "result"
    proc = subprocess.Popen([str(REPO / "tools" / "vm" / "run-in-vm.sh"), "--", sys.executable,
                             str(prog), str(result)], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**os.environ, "HIL_TIMEOUT": "600"})
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.extend(proc.stderr or []), daemon=True)
    reader.start()
    assert proc.stdout is not None
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if "command: started" in line:
                os.killpg(proc.pid, signal.SIGINT)
                break
        lines += proc.stdout.readlines()
        rc = proc.wait(timeout=900)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        _stop_qemus(before)
    reader.join(timeout=60)
    text = "".join(lines) + "".join(err)
    assert rc == 130, text
    assert "command: interrupted, partial result written" in "".join(lines), text
    assert (result.parent / "result.partial").read_text().startswith("stopped by SIGINT")
    assert "Power down" not in text and "reboot:" not in text, text
    assert "stopped without running" not in text, text
    end = time.monotonic() + 30  # qemu is reaped by the script before it exits
    while _qemus() - before and time.monotonic() < end:
        time.sleep(0.2)
    assert not _qemus() - before, "a qemu was left running"


def test_ctrl_c_to_a_hil_run_in_the_vm_keeps_its_partial_result(tmp_path: Path) -> None:
    """The issue's case itself: Ctrl-C to `host_sim hil` running in the emulated kernel (what
    `make hil` does there) once its progress shows: the run writes its partial result
    (adapt_sw_lockstep.partial.csv and .partial.json inside the VM, on this machine's disk
    over 9p), says where it stopped, and run-in-vm.sh exits 130."""
    before = _qemus()
    out = tmp_path / "hil"
    proc = subprocess.Popen([str(REPO / "tools" / "vm" / "run-in-vm.sh"), "--", sys.executable,
                             "-m", "host_sim", "hil", "--mode", "lockstep", "--steps", "20000",
                             "--no-bus-log", "--out", str(out)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            env={**os.environ, "HIL_TIMEOUT": "600"})
    out_lines: list[str] = []
    reader = threading.Thread(target=lambda: out_lines.extend(proc.stdout or []), daemon=True)
    reader.start()
    assert proc.stderr is not None
    err = []
    try:
        for line in proc.stderr:  # the progress lines go to stderr
            err.append(line)
            if "hil lockstep adapt_sw: 10%" in line:
                os.killpg(proc.pid, signal.SIGINT)
                break
        err += proc.stderr.readlines()
        rc = proc.wait(timeout=900)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        _stop_qemus(before)
    reader.join(timeout=60)
    text = "".join(out_lines) + "".join(err)
    assert rc == 130, text
    partial = out / "adapt_sw_lockstep.partial.json"
    assert partial.exists(), text
    assert (out / "adapt_sw_lockstep.partial.csv").stat().st_size > 0, text
    assert "SIGINT" in partial.read_text(), partial.read_text()
    assert "Power down" not in text and "stopped without running" not in text, text
