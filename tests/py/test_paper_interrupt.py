"""An interrupted `host_sim paper` leaves the folder's last complete run as it was, and its
own files apart, marked: OUT.partial with INCOMPLETE.md saying what stopped it and which
cases finished."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from host_sim.paper.reproduce import MARK, partial_dir, reproduce

PREVIOUS = {"metrics.md": "# the previous run\n", "metrics.json": "{\"run\": \"previous\"}\n",
            "fixed.csv": "previous\n", "adapt.csv": "previous\n",
            "fig3_error_metric_tracking.png": "previous\n", "params.json": "{}\n"}


def test_sigint_after_the_first_case_leaves_the_previous_run_whole(tmp_path) -> None:
    out = tmp_path / "paper"
    out.mkdir()
    for name, text in PREVIOUS.items():
        (out / name).write_text(text)
    proc = subprocess.Popen([sys.executable, "-m", "host_sim", "paper", "--out", str(out)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:  # the progress: "case adapt: ..." once the first case is saved
        seen.append(line)
        if line.startswith("case adapt:"):
            proc.send_signal(signal.SIGINT)
            break
    else:
        proc.wait()
        pytest.fail(f"no second case started: {''.join(seen)[-2000:]}")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    # the folder's run is still the previous one, file for file, and nothing was added
    assert sorted(p.name for p in out.iterdir()) == sorted(PREVIOUS)
    for name, text in PREVIOUS.items():
        assert (out / name).read_text() == text, name
    # the interrupted run is beside it, marked, with the first case whole
    work = partial_dir(out)
    assert work == tmp_path / "paper.partial"
    mark = (work / MARK).read_text()
    assert "SIGINT" in mark and "Cases finished: fixed." in mark and str(out) in mark
    for name in ("fixed.csv", "fixed_inputs.csv", "fixed_params.json", "params.json"):
        assert (work / name).stat().st_size > 0, name
    assert not (work / "metrics.md").exists()
    assert "paper.partial" in err and MARK in err


def test_a_folder_in_the_way_is_refused_not_removed(tmp_path) -> None:
    """OUT.partial that is not an incomplete paper run (no INCOMPLETE.md) is the user's: the
    run refuses to start, one line, exit 2, and the folder is kept."""
    out = tmp_path / "paper"
    theirs = partial_dir(out)
    theirs.mkdir()
    (theirs / "notes.txt").write_text("mine\n")
    with pytest.raises(ValueError, match="not an incomplete paper run"):
        reproduce(out, progress=False)
    r = subprocess.run([sys.executable, "-m", "host_sim", "paper", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    assert r.returncode == 2
    assert r.stderr.startswith("host_sim: error: ") and r.stderr.count("\n") == 1
    assert (theirs / "notes.txt").read_text() == "mine\n"


def test_the_partial_folder_of_the_current_folder(tmp_path, monkeypatch) -> None:
    """--out . stages into ../NAME.partial, not '.partial'."""
    monkeypatch.chdir(tmp_path)
    assert partial_dir(Path(".")) == tmp_path.parent / f"{tmp_path.name}.partial"
    assert partial_dir(Path("out/paper")) == Path("out/paper.partial")
