"""Ctrl-C to `host_sim campaign` at ten moments of its life (before the cluster is up, while
it starts, as the chunks are submitted, after 1, 3, 6 and 9 of its 10 chunks, as the report
begins, after its first figure, while the next is drawn), and SIGTERM while chunks run: each
ends with exit 130 (143), a report that says at its top that it was interrupted and how many
runs finished, only figures that exist linked, no traceback or swallowed KeyboardInterrupt,
and no process of the campaign left. Each moment is chosen by the progress the campaign
shows (its stderr lines, its files), not by a sleep."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from conftest import REPO

RUNS, CHUNK = 20, 2  # ten chunks


def _campaign(tmp: Path) -> Path:
    """paper.toml made small: 0.4 s runs (the criteria fail them all; what counts here is
    the life of the process, not the rate)."""
    text = (REPO / "host_sim" / "campaigns" / "paper.toml").read_text()
    text = text.replace('"../scenarios/paper.toml"',
                        '"' + str(REPO / "host_sim" / "scenarios" / "paper.toml") + '"')
    text = re.sub(r"(?m)^duration_s = .*$", "duration_s = 0.4\ntransient_s = 0.1", text)
    path = tmp / "small.toml"
    path.write_text(text)
    return path


class _Stderr:
    """The child's stderr, read by a thread as it comes."""

    def __init__(self, proc: subprocess.Popen[bytes]) -> None:
        self.text = ""
        self._proc = proc
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        assert self._proc.stderr is not None
        fd = self._proc.stderr.fileno()
        while chunk := os.read(fd, 4096):
            self.text += chunk.decode(errors="replace")

    def join(self) -> str:
        self._thread.join(timeout=60)
        return self.text


def _parts(out: Path) -> int:
    return len(list((out / "parts").glob("*.parquet")))


def _until(what: str, cond: Callable[[], bool], proc: subprocess.Popen[bytes]) -> None:
    """Wait until cond() (the moment has come); fail if the campaign ended first or it never
    came (the deadline only bounds a hang)."""
    end = time.monotonic() + 300
    while not cond():
        assert proc.poll() is None, f"the campaign ended before {what}"
        assert time.monotonic() < end, f"never saw {what}"
        time.sleep(0.02)


def _moments(out: Path, err: _Stderr) -> dict[str, list[tuple[str, Callable[[], bool]]]]:
    def seen(s: str) -> Callable[[], bool]:
        return lambda: s in err.text

    def parts(k: int) -> Callable[[], bool]:
        return lambda: _parts(out) >= k

    def exists(name: str) -> Callable[[], bool]:
        return lambda: (out / name).exists()

    return {
        "before the cluster is up": [("the start line", seen("starting 2 workers"))],
        "while the cluster starts": [("the start line", seen("starting 2 workers")),
                                     ("a worker process", lambda: _workers_seen(err))],
        "as the chunks are submitted": [("the plan", seen("runs in 10 chunks"))],
        "after 1 chunk": [("1 part", parts(1))],
        "after 3 chunks": [("3 parts", parts(3))],
        "after 6 chunks": [("6 parts", parts(6))],
        "after 9 chunks": [("9 parts", parts(9))],
        "as the report begins": [("the report line", seen("writing the report"))],
        "after the first figure": [("worst.png", exists("worst.png"))],
        "while the next figure is drawn": [("worst.png", exists("worst.png")),
                                           ("a moment of matplotlib", _soon())],
    }


def _soon() -> Callable[[], bool]:
    """True from 0.2 s after its first call: inside the drawing of campaign.png, which takes
    over a second, so the moment lands in it whatever the load."""
    start: list[float] = []

    def cond() -> bool:
        start.append(time.monotonic())
        return start[-1] - start[0] >= 0.2
    return cond


_PID: list[int] = []


def _workers_seen(_err: _Stderr) -> bool:
    """A process of the campaign's session besides it and its watcher: the cluster is being
    started."""
    return len(_session(_PID[0])) >= 3


def _session(sid: int) -> list[int]:
    """Live processes (not zombies) of session sid."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(d.name))
    return pids


def _cmdline(pid: int) -> str:
    try:
        return (Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
                + " | " + Path(f"/proc/{pid}/stat").read_text()[:80])
    except OSError:
        return "?"


def _interrupt(tmp_path: Path, moment: str, sig: signal.Signals, group: bool) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "host_sim", "campaign", str(_campaign(tmp_path)), "--runs",
         str(RUNS), "--chunk", str(CHUNK), "--workers", "2", "--require", "0", "-o", str(out)],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    _PID[:] = [proc.pid]
    err = _Stderr(proc)
    try:
        for what, cond in _moments(out, err)[moment]:
            _until(what, cond, proc)
        if group:
            os.killpg(proc.pid, sig)  # as a terminal's Ctrl-C reaches every process
        else:
            os.kill(proc.pid, sig)  # as kill and CI time-outs send it
        rc = proc.wait(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    text = err.join()
    at_exit = {pid: _cmdline(pid) for pid in _session(proc.pid)}
    # multiprocessing's resource tracker ends when the campaign's end closes its pipe, so
    # it may still be on its way out: a process that has not gone in 30 s is a stray
    end = time.monotonic() + 30
    while _session(proc.pid) and time.monotonic() < end:
        time.sleep(0.05)
    left = {pid: at_exit.get(pid) or _cmdline(pid) for pid in _session(proc.pid)}
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert rc == 128 + sig, text
    for bad in ("Traceback", "KeyboardInterrupt", "Exception ignored"):
        assert bad not in text, text
    assert f"interrupted by {sig.name}" in text
    assert not left, f"processes of the campaign left: {left}"
    report = (out / "report.md").read_text()
    head = report.splitlines()[2]
    m = re.match(rf"\*\*Interrupted by {sig.name}: (\d+) of {RUNS} planned runs finished",
                 head)
    assert m, report
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted_by"] == sig.name and s["runs_planned"] == RUNS
    assert int(m.group(1)) == s["runs"] + s["not_plants"] <= RUNS
    assert int(m.group(1)) == CHUNK * _parts(out)  # the finished chunks are all kept
    for fig in re.findall(r"!\[[^]]*\]\(([^)]+)\)", report):
        assert (out / fig).is_file(), f"the report links {fig}, which was not written"


@pytest.mark.parametrize("moment", list(_moments(Path("."), None)))  # type: ignore[arg-type]
def test_ctrl_c_at_any_moment(tmp_path: Path, moment: str) -> None:
    """SIGINT to the campaign's process group at this moment: 130 and an honest report."""
    _interrupt(tmp_path, moment, signal.SIGINT, group=True)


def test_sigterm_while_chunks_run(tmp_path: Path) -> None:
    """SIGTERM to the campaign's own process while chunks run: 143 and an honest report."""
    _interrupt(tmp_path, "after 3 chunks", signal.SIGTERM, group=False)
