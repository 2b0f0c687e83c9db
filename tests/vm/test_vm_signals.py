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


def _interrupt(argv: list[str], marker: str, watch: str) -> tuple[int, str, str]:
    """Run `run-in-vm.sh -- argv` in a session of its own; when a line of its `watch` stream
    ("stdout" or "stderr") holds marker, SIGINT to its process group (as a terminal sends it).
    Returns the exit status, the watched stream and everything it printed. The VM is killed
    and no qemu is left whatever happens."""
    before = _qemus()
    proc = subprocess.Popen([str(REPO / "tools" / "vm" / "run-in-vm.sh"), "--", *argv],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            env={**os.environ, "HIL_TIMEOUT": "600"})
    watched = proc.stdout if watch == "stdout" else proc.stderr
    other = proc.stderr if watch == "stdout" else proc.stdout
    assert watched is not None and other is not None
    rest: list[str] = []
    reader = threading.Thread(target=lambda: rest.extend(other), daemon=True)
    reader.start()
    lines: list[str] = []
    try:
        for line in watched:
            lines.append(line)
            if marker in line:
                os.killpg(proc.pid, signal.SIGINT)
                break
        lines += watched.readlines()
        rc = proc.wait(timeout=900)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        _stop_qemus(before)
    reader.join(timeout=60)
    end = time.monotonic() + 30  # qemu is reaped by the script before it exits
    while _qemus() - before and time.monotonic() < end:
        time.sleep(0.2)
    left = _qemus() - before
    _stop_qemus(before)
    assert not left, "a qemu was left running"
    return rc, "".join(lines), "".join(lines) + "".join(rest)


def test_ctrl_c_reaches_the_command_in_the_vm(tmp_path: Path) -> None:
    """SIGINT to run-in-vm.sh's process group after the command printed its first line:
    exit 130, the partial file written inside, the command's output shown, no 'reboot: Power
    down', no qemu left."""
    prog = tmp_path / "prog.py"
    prog.write_text(PROGRAM)
    result = tmp_path / "result"
    rc, out, text = _interrupt([sys.executable, str(prog), str(result)], "command: started",
                               "stdout")
    assert rc == 130, text
    assert "command: interrupted, partial result written" in out, text
    assert (result.parent / "result.partial").read_text().startswith("stopped by SIGINT")
    assert "Power down" not in text and "reboot:" not in text, text
    assert "stopped without running" not in text, text


def test_ctrl_c_to_a_hil_run_in_the_vm_keeps_its_partial_result(tmp_path: Path) -> None:
    """The issue's case itself: Ctrl-C to `host_sim hil` running in the emulated kernel (what
    `make hil` does there) once its progress shows: the run writes its partial result
    (adapt_sw_lockstep.partial.csv and .partial.json inside the VM, on this machine's disk
    over 9p), says where it stopped, and run-in-vm.sh exits 130."""
    out = tmp_path / "hil"
    rc, _, text = _interrupt([sys.executable, "-m", "host_sim", "hil", "--mode", "lockstep",
                              "--steps", "20000", "--no-bus-log", "--out", str(out)],
                             "hil lockstep adapt_sw: 10%", "stderr")  # progress: stderr
    assert rc == 130, text
    partial = out / "adapt_sw_lockstep.partial.json"
    assert partial.exists(), text
    assert (out / "adapt_sw_lockstep.partial.csv").stat().st_size > 0, text
    assert "SIGINT" in partial.read_text(), partial.read_text()
    assert "Power down" not in text and "stopped without running" not in text, text
