"""docs/bus.md's walk-through (HIL + XCP + the live view on one bus of tools/with-bus, where
the kernel has no vcan), run as the page writes it: its shell blocks are read out of the page
(each marked by an HTML comment `<!-- walkthrough: ... -->`), so that the page cannot drift
from what works. Each step is checked for what the page says it does, and the live view's
picture for the run's data."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time
import urllib.request
from pathlib import Path

import pytest

from conftest import HUB, REPO, SHIM

PAGE = REPO / "docs" / "bus.md"
BLOCK = re.compile(r"<!-- walkthrough: (?P<label>[^>]*?) -->\n```sh\n(?P<body>.*?)```", re.S)
LABELS = ["setup", "terminal 1, in the background", "terminal 2",
          "terminal 3, serves until Ctrl-C", "terminal 3"]
LIM_RED = (0xD6, 0x27, 0x28)  # the +-S_LIM lines' colour on the page (host_sim/monitor/page.py)


def steps() -> list[tuple[str, str]]:
    """The page's marked shell blocks, in order: (label, the block as written)."""
    return [(m["label"], m["body"]) for m in BLOCK.finditer(PAGE.read_text())]


def test_the_page_marks_each_step_of_the_walkthrough() -> None:
    """The walk-through's blocks are all marked, in the order a user runs them, and every
    terminal's block is on the one named bus."""
    found = steps()
    assert [label for label, _ in found] == LABELS
    for label, body in found[1:]:
        assert body.startswith(". .venv/bin/activate\n"), label
        for line in body.splitlines()[1:]:
            if "tools/with-bus" in line:
                assert "tools/with-bus --bus demo -- " in line, line


def trace_per_tenth(png: Path) -> list[int]:
    """The pixels of a drawn trace in each tenth (left to right) of the page's first chart,
    S (the top 2 % to 19 % of the page, left of its legend at 57 % of the width): coloured
    pixels (channels more than 60 apart) other than the red +-S_LIM lines. Grid, axes and
    text are grey or black; a chart without data has none in any tenth."""
    import numpy as np
    from PIL import Image
    px = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    h, w, _ = px.shape
    chart = px[int(0.02 * h):int(0.19 * h), int(0.05 * w):int(0.57 * w)]
    coloured = chart.max(axis=2) - chart.min(axis=2) > 60
    red = np.all(np.abs(chart - np.array(LIM_RED)) <= 60, axis=2)
    xs = np.nonzero(coloured & ~red)[1]
    return [int(n) for n in np.histogram(xs, bins=10, range=(0, chart.shape[1]))[0]]


def _skip_reason() -> str | None:
    import shutil
    if not (SHIM.exists() and HUB.exists()):
        return "needs make all (build/host/canshim.so, canshim_hub)"
    if shutil.which("chromium") is None and shutil.which("chromium-browser") is None:
        return "needs chromium for the live view's picture (tools/setup.sh)"
    if not (REPO / ".venv" / "bin" / "activate").exists():
        return "needs the venv the page activates (.venv, tools/setup.sh)"
    return None


def _env() -> dict[str, str]:
    """A fresh shell's environment: nothing of a bus or a venv this process may be on."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "RBFCTL_TRANSPORT", "CANSHIM_BUS", "VIRTUAL_ENV",
                        "RBFCTL_IN_NETNS", "PYTHONPATH")}
    env["PATH"] = ":".join(p for p in env.get("PATH", "").split(":") if ".venv" not in p)
    return env


class Background:
    """A block run in the background in a session of its own, its output gathered."""

    def __init__(self, body: str, stdout_only: bool = False) -> None:
        self.proc = subprocess.Popen(["bash", "-c", body], cwd=REPO, env=_env(), text=True,
                                     stdout=subprocess.PIPE, start_new_session=True,
                                     stderr=subprocess.STDOUT)
        self.lines: list[str] = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)

    def wait_for(self, pattern: str, timeout: float) -> re.Match:
        """The first line matching pattern, once printed (fails if the block ends first)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.lines):
                m = re.search(pattern, line)
                if m:
                    return m
            if self.proc.poll() is not None and not self._t.is_alive():
                break
            time.sleep(0.1)
        raise AssertionError(f"no {pattern!r} in: {''.join(self.lines)}")

    def finish(self, timeout: float) -> tuple[int, str]:
        """Its exit status and everything it printed."""
        rc = self.proc.wait(timeout=timeout)
        self._t.join(timeout=10)
        return rc, "".join(self.lines)

    def stop(self, sig: int = signal.SIGINT) -> None:
        """A signal to its whole session, as Ctrl-C in a terminal sends one to the job."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, sig)


def _run(body: str, timeout: float) -> subprocess.CompletedProcess:
    """body in bash, in a session of its own: on a time-out the whole session goes (its
    with-bus, hub, monitor and browser too), not bash alone."""
    proc = subprocess.Popen(["bash", "-ec", body], cwd=REPO, env=_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.skipif(_skip_reason() is not None, reason=str(_skip_reason()))
def test_the_walkthrough_runs_as_the_page_writes_it() -> None:
    """setup; terminal 1's real-time HIL run in the background (the bus's hub); terminal 2's
    XCP read, write and read back; terminal 3's live view served on 127.0.0.1 (fetched from
    this namespace, stopped with Ctrl-C), then its picture, which shows the S line; at the
    end terminal 1's summary, measured on the bus demo, and the hub's count."""
    found = dict(steps())
    live = REPO / "out" / "bus" / "live.png"
    live.unlink(missing_ok=True)
    setup = _run(found["setup"], timeout=600)
    assert setup.returncode == 0, setup.stdout + setup.stderr
    assert re.fullmatch(r"[0-9a-f]{32}\n", (REPO / "out" / "bus" / "xcp.hex").read_text())
    hil = Background(found["terminal 1, in the background"])
    serve: Background | None = None
    try:
        hil.wait_for(r"hil real time adapt_sw: 10%", timeout=120)
        xcp = _run(found["terminal 2"], timeout=120)
        assert xcp.returncode == 0, xcp.stdout + xcp.stderr
        lines = xcp.stdout.splitlines()
        assert re.fullmatch(r"S = -?[0-9.e+-]+ m/s", lines[0]), lines
        assert re.fullmatch(r"u = -?[0-9.e+-]+ N", lines[1]), lines
        assert lines[2:] == ["k_s = 20 1/s", "k_s = 30: accepted, in effect from the next period",
                             "k_s = 30 1/s"]
        assert xcp.stderr.count("with-bus: joined bus demo") == 3
        serve = Background(found["terminal 3, serves until Ctrl-C"])
        url = serve.wait_for(r"(http://127\.0\.0\.1:\d+/)", timeout=120).group(1)
        page = urllib.request.urlopen(url, timeout=30).read().decode()
        assert "bokeh" in page.lower()
        serve.stop()
        rc, out = serve.finish(timeout=60)
        assert rc == 130, out  # with-bus: interrupted
        shot = _run(found["terminal 3"], timeout=180)
        assert shot.returncode == 0, shot.stdout + shot.stderr
        tenths = trace_per_tenth(live)
        print(f"walk-through: the S chart's trace pixels per tenth of its width: {tenths}")
        assert min(tenths) > 20, tenths  # the run's S, drawn across the whole window
        rc, out = hil.finish(timeout=240)
    finally:
        for job in (serve, hil):
            if job is not None:
                job.stop(signal.SIGTERM)
    assert rc == 0, out
    assert ("measured on: canshim: CAN_RAW sockets mapped onto AF_UNIX datagrams on bus 'demo' "
            "(tools/with-bus)") in out
    assert re.search(r"realtime: 60000 steps in [0-9.]+ s", out), out
    m = re.search(r"with-bus: bus demo: canshim_hub: (\d+) frames forwarded, (\d+) dropped", out)
    assert m, out
    print(f"walk-through: the hub forwarded {m[1]} frames, dropped {m[2]}")
    assert Path(REPO / "out" / "bus" / "adapt_sw_realtime.json").exists()
