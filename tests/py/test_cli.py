"""python -m host_sim: --help everywhere, clear errors, a small run end to end."""
from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import PAPER_PARAMS, PAPER_SCENARIO, PAPER_TRAINING, REPO


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "host_sim", *args], capture_output=True,
                          text=True, cwd=REPO, timeout=300)


@pytest.mark.parametrize("cmd", [[], ["train"], ["run"], ["paper"], ["check"], ["bench"]])
def test_help(cmd: list[str]) -> None:
    proc = _cli(*cmd, "--help")
    assert proc.returncode == 0
    assert "usage:" in proc.stdout


def test_no_command_is_a_usage_error() -> None:
    proc = _cli()
    assert proc.returncode == 2 and "COMMAND" in proc.stderr


def test_missing_scenario_is_a_clear_error(tmp_path) -> None:
    proc = _cli("run", str(tmp_path / "nope.toml"))
    assert proc.returncode == 2
    assert "no such scenario file" in proc.stderr


def test_check_command(tmp_path) -> None:
    proc = _cli("check", str(PAPER_PARAMS))
    assert proc.returncode == 0 and "accepted" in proc.stdout
    bad = tmp_path / "bad.json"
    bad.write_text(PAPER_PARAMS.read_text().replace('"phi": 0.01', '"phi": -1'))
    proc = _cli("check", str(bad))
    assert proc.returncode == 2 and "phi must be > 0" in proc.stderr


def test_train_and_run_one_case(tmp_path) -> None:
    params = tmp_path / "p.json"
    proc = _cli("train", str(PAPER_TRAINING), "-o", str(params), "--plots", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "fig1_training_data.png").exists()
    proc = _cli("run", str(PAPER_SCENARIO), "--case", "fixed", "--params", str(params),
                "--out", str(tmp_path / "run"), "--controller", "numpy", "-q")
    assert proc.returncode == 0, proc.stderr
    assert "| fixed |" in proc.stdout
    assert (tmp_path / "run" / "fixed.png").exists()
    assert (tmp_path / "run" / "fixed_params.json").exists()
