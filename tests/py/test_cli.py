"""python -m host_sim: --help everywhere, clear errors, a small run end to end."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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


@pytest.mark.parametrize("args, message", [
    (["check", "host_sim"], "host_sim: is a directory, not a parameter file"),
    (["run", str(PAPER_SCENARIO), "--case", "adapt", "--out", "README.md"],
     "README.md: exists and is not a folder"),
    (["train", str(PAPER_TRAINING), "-o", "host_sim"], "host_sim: is a folder"),
    (["check", "README.md"], "README.md: not valid JSON"),
    (["hil", "--steps", "-5"], "argument --steps: -5 is outside 1..1000000000"),
    (["hil", "--steps", "ten"], "argument --steps: 'ten' is not a whole number"),
    (["bench", "--repeat", "0"], "argument --repeat: 0 is outside 1..1000"),
    (["hil", "--rate", "nan"], "argument --rate: nan is outside (0, 100000]"),
    (["hil", "--rate", "fast"], "argument --rate: 'fast' is not a number"),
    (["rtbench", "--seconds", "0"], "argument --seconds: 0 is outside (0, 86400]"),
    (["campaign", "x.toml", "--chunk", "0"], "argument --chunk: 0 is outside 1..100000"),
])
def test_paths_of_the_wrong_kind_are_errors_not_tracebacks(args: list[str], message: str) -> None:
    proc = _cli(*args)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr


def _interrupt_run(tmp_path, sig: int) -> tuple[subprocess.CompletedProcess, str]:
    """Start a SIL run, send sig once it has made progress, and collect what it says."""
    import time
    proc = subprocess.Popen([sys.executable, "-m", "host_sim", "run", str(PAPER_SCENARIO),
                             "--case", "adapt", "--no-plots", "--out", str(tmp_path)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    seen = ""
    deadline = time.monotonic() + 120
    while "10%" not in seen and time.monotonic() < deadline:
        seen += proc.stderr.readline()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, seen + err), seen


@pytest.mark.parametrize("signame, status", [("SIGINT", 130), ("SIGTERM", 143)])
def test_an_interrupted_run_leaves_a_partial_result_and_no_half_file(tmp_path, signame: str,
                                                                     status: int) -> None:
    import json
    import signal
    proc, _ = _interrupt_run(tmp_path, int(signal.Signals[signame]))
    assert proc.returncode == status, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"interrupted by {signame} at step" in proc.stderr
    assert not (tmp_path / "adapt.csv").exists()  # the final names are for whole runs only
    note = json.loads((tmp_path / "adapt.partial.json").read_text())
    k = note["interrupted_at_step"]
    assert note["interrupted_by"] == signame and 0 < k < note["steps_planned"] == 20000
    rows = (tmp_path / "adapt.partial.csv").read_text().splitlines()
    assert len(rows) == k + 1  # header + every step it ran, each row whole
    assert len(rows[-1].split(",")) == len(rows[0].split(","))
    assert not list(tmp_path.glob(".*.part"))  # no temporary file left behind


def test_make_help_names_every_target() -> None:
    """make help used to omit test-c, test-py, test-hil, cppcheck and target-check."""
    import re
    text = (REPO / "Makefile").read_text()
    phony = set()
    for m in re.finditer(r"^\.PHONY:((?:.*\\\n)*.*)$", text, re.M):
        phony |= set(m.group(1).replace("\\", " ").split())
    phony -= {"FORCE", "all"}
    helped = subprocess.run(["make", "-s", "-C", str(REPO), "help"], capture_output=True,
                            text=True, timeout=60).stdout
    missing = sorted(t for t in phony if not re.search(rf"^make {re.escape(t)}\b", helped, re.M))
    assert not missing, f"make help does not name {missing}"


def test_make_hil_takes_another_scenario() -> None:
    """make hil SCENARIO=FILE CASE=NAME passes both to host_sim hil, in lockstep and in real
    time (a campaign's report prints that command for each worst run)."""
    out = subprocess.run(["make", "-n", "-C", str(REPO), "hil", "SCENARIO=w/run-000042.toml",
                          "CASE=adapt_sw"], capture_output=True, text=True, timeout=60).stdout
    assert out.count("host_sim hil w/run-000042.toml --case adapt_sw --mode") == 2
    plain = subprocess.run(["make", "-n", "-C", str(REPO), "hil"], capture_output=True,
                           text=True, timeout=60).stdout
    assert plain.count("host_sim hil   --mode") == 2 and "--case" not in plain


def test_the_installed_command_runs_from_any_folder(tmp_path) -> None:
    """host_sim used to run only from the repository root; tools/setup.sh installs it."""
    exe = REPO / ".venv" / "bin" / "host-sim"
    assert exe.exists(), "tools/setup.sh installs host_sim editable (pip install -e .)"
    proc = subprocess.run([str(exe), "check", str(PAPER_PARAMS)], capture_output=True,
                          text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0 and "accepted" in proc.stdout, proc.stderr
    assert (REPO / "LICENSE").read_text().startswith("MIT License")


def _one_line_missing_module(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    [line] = proc.stderr.splitlines()
    assert line.startswith("host_sim: error: the Python module '"), line
    assert "is missing" in line and "tools/setup.sh" in line and ". .venv/bin/activate" in line


def test_without_the_venvs_packages_a_missing_module_is_one_line() -> None:
    """python -S: the venv's interpreter without its site-packages, as a python outside the
    venv (numpy, can, elftools, ... all missing): one line that says what to do, exit 2."""
    hidden = subprocess.run([sys.executable, "-S", "-c", "import can"], capture_output=True)
    assert hidden.returncode != 0, "python -S still finds python-can: the test shows nothing"
    proc = subprocess.run([sys.executable, "-S", "-m", "host_sim", "--version"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    _one_line_missing_module(proc)
    assert sys.executable in proc.stderr  # which python it was


def test_the_system_python_says_what_to_do() -> None:
    """/usr/bin/python3, where it lacks the packages: what a user outside the venv meets."""
    system = "/usr/bin/python3"
    if not Path(system).exists() or subprocess.run([system, "-c", "import can, numpy"],
                                                   capture_output=True).returncode == 0:
        pytest.skip("no /usr/bin/python3 without python-can and numpy here")
    proc = subprocess.run([system, "-m", "host_sim", "--version"], capture_output=True,
                          text=True, cwd=REPO, timeout=120)
    _one_line_missing_module(proc)


def test_the_guard_names_the_package_and_keeps_our_own_bugs_loud() -> None:
    from host_sim.__main__ import missing_module
    said = missing_module(ModuleNotFoundError("No module named 'can'", name="can"))
    assert said is not None and "'can' (package python-can)" in said
    assert missing_module(ModuleNotFoundError("x", name="host_sim.nope")) is None


def test_version_inside_the_venv() -> None:
    from host_sim import __version__
    proc = _cli("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"host_sim {__version__}"
