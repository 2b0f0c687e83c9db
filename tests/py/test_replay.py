"""build/host/ctl_replay: same outputs as SIL on recorded inputs; clear errors on bad input."""
from __future__ import annotations

import io
import subprocess

import numpy as np
import pytest

from conftest import BUILD, PAPER_PARAMS
from host_sim.sil.native import SilController
from host_sim.sil.runner import run_case

REPLAY = BUILD / "ctl_replay"


def _replay(params: str, text: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(REPLAY), params], input=text, capture_output=True, text=True,
                          timeout=60)


def test_replay_reproduces_the_sil_run(paper_scenario, paper_params, tmp_path) -> None:
    """Replaying a SIL run's inputs gives the SIL outputs (to the 9 digits printed)."""
    r = run_case(paper_scenario, paper_scenario.case("pulse_fixed_sw"), SilController,
                 params=paper_params)
    inputs = tmp_path / "in.csv"
    r.inputs_csv(inputs)
    case_params = tmp_path / "case_params.json"
    r.params_json(case_params)
    proc = _replay(str(case_params), inputs.read_text())
    assert proc.returncode == 0, proc.stderr
    header = proc.stdout.splitlines()[0].split(",")
    assert header == r.columns
    out = np.loadtxt(io.StringIO(proc.stdout), delimiter=",", skiprows=1)
    assert out.shape == r.record.shape
    assert np.allclose(out, r.record, rtol=2e-8, atol=1e-12)
    assert "20000 steps, 0 rejected" in proc.stderr


def test_required_output_columns_present() -> None:
    """t, u, u_c, u_sw, S and every estimate are written."""
    proc = _replay(str(PAPER_PARAMS), "t,x1,x2,yd0,yd1,yd2\n0,0,0,0,0,0\n")
    assert proc.returncode == 0, proc.stderr
    header = proc.stdout.splitlines()[0].split(",")
    for col in ["t", "u", "u_c", "u_sw", "S"] + [f"theta_f_{i}" for i in range(9)] + ["theta_g_0"]:
        assert col in header


def test_nan_rows_are_rejected_by_the_controller_and_counted() -> None:
    """NaN/Inf values reach the controller, which answers with the safe output and status -20."""
    text = ("t,x1,x2,yd0,yd1,yd2,extra\n0,0.1,0,0,0,0,x\n0.001,nan,0,0,0,0,y\n"
            "0.002,0,inf,0,0,0,z\n0.003,0.1,0,0,0,0,w\n")
    proc = _replay(str(PAPER_PARAMS), text)
    assert proc.returncode == 0, proc.stderr
    rows = [line.split(",") for line in proc.stdout.splitlines()]
    status = rows[0].index("status")
    u = rows[0].index("u")
    assert [int(float(r[status])) for r in rows[1:]] == [0, -20, -20, 0]
    assert float(rows[2][u]) == 0.0
    assert "2 rejected (non-finite 2" in proc.stderr


@pytest.mark.parametrize("text, code, message", [
    ("", 2, "empty input"),
    ("t,x1,yd0,yd1,yd2\n", 2, "no column 'x2'"),
    ("x1,x2,yd0,yd1,yd2\n", 2, "no column 't'"),
    ("t,x1,x2,yd0,yd1\n", 2, "no column 'yd2'"),
    ("t,x1,x2,yd0,yd1,yd2\n0,0,0,0,0\n", 2, "line 2: 5 fields, the header has 6"),
    ("t,x1,x2,yd0,yd1,yd2\n0,0,0,0,0,0\n0.001,abc,0,0,0,0\n", 2,
     "line 3, column x1: 'abc' is not a number"),
    ("t,x1,x2,yd0,yd1,yd2\n-1,0,0,0,0,0\n", 2, "line 2, column t"),
    ("t,x1,x2,yd0,yd1,yd2\nnan,0,0,0,0,0\n", 2, "line 2, column t"),
    # beyond 9.22e12 s, t * 1e6 overflowed llround(): such rows reached the controller as
    # 2^63 us, were rejected as "time not after previous", and the run exited 0
    ("t,x1,x2,yd0,yd1,yd2\n0,0,0,0,0,0\n1e13,0,0,0,0,0\n", 2,
     "line 3, column t: '1e13' is not a time in seconds from 0 to 9e+12"),
])
def test_bad_csv_names_the_line(text: str, code: int, message: str) -> None:
    proc = _replay(str(PAPER_PARAMS), text)
    assert proc.returncode == code
    assert message in proc.stderr


def test_bad_params_file(tmp_path) -> None:
    """A bad PARAMS.json exits 1 with the field named; a missing one says so."""
    bad = tmp_path / "p.json"
    bad.write_text(PAPER_PARAMS.read_text().replace('"s_lim": 0.1', '"s_lim": "big"'))
    proc = _replay(str(bad), "t,x1,x2,yd0,yd1,yd2\n")
    assert proc.returncode == 1
    assert "s_lim: expected a number" in proc.stderr
    proc = _replay(str(tmp_path / "none.json"), "")
    assert proc.returncode == 1 and "cannot open" in proc.stderr


def test_usage_and_help() -> None:
    assert subprocess.run([str(REPLAY)], capture_output=True).returncode == 2
    proc = subprocess.run([str(REPLAY), "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "PARAMS.json" in proc.stdout
