"""Signals held off or only flagged are not lost: a second signal under signals_flagged()
(the campaign's) ends the process at once, and one that arrives while `make paper` moves a
finished run into place is acted on once the run is whole."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import REPO

TWICE = textwrap.dedent("""
    import os, signal, sys, time
    from host_sim.support.interrupt import signals_flagged
    with signals_flagged() as flag:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
        print("first:", flag.name, flush=True)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2)
        print("still running after the second", flush=True)
""")


def test_a_second_signal_under_signals_flagged_stops_the_process_at_once() -> None:
    proc = subprocess.run([sys.executable, "-c", TWICE], cwd=REPO, capture_output=True,
                          text=True, timeout=60)
    assert proc.stdout.splitlines() == ["first: SIGINT"], proc.stdout
    assert proc.returncode == -signal.SIGINT, (proc.returncode, proc.stderr)
    assert "SIGINT again: stopping now" in proc.stderr


def test_a_signal_while_the_paper_run_moves_in_is_acted_on_after(tmp_path: Path,
                                                                 monkeypatch) -> None:
    """SIGTERM in the middle of _publish: every file still moves (the run in out is whole),
    the work folder goes, and then the signal takes effect (Interrupted, SIGTERM)."""
    from host_sim.paper import reproduce
    from host_sim.support.interrupt import Interrupted, signals_interrupt
    work, out = tmp_path / "paper.partial", tmp_path / "paper"
    work.mkdir()
    out.mkdir()
    for name in ("a.csv", "b.csv", "metrics.md", reproduce.MARK):
        (work / name).write_text(name)
    real_replace = os.replace
    sent: list[int] = []

    def replace_and_signal(src: object, dst: object) -> None:
        if not sent:
            sent.append(1)
            os.kill(os.getpid(), signal.SIGTERM)
        real_replace(src, dst)  # type: ignore[arg-type]

    monkeypatch.setattr(reproduce.os, "replace", replace_and_signal)
    with signals_interrupt(), pytest.raises(Interrupted) as exc:
        reproduce._publish(work, out, ["fixed"])
    assert exc.value.signum == signal.SIGTERM
    assert sorted(p.name for p in out.iterdir()) == ["a.csv", "b.csv", "metrics.md"]
    assert not work.exists()
