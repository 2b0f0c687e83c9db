"""Shared fixtures: the repository root, a built tree, the paper scenario and its parameters."""
from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

# A runner may start the tests with SIGINT ignored (an asynchronous job of a shell without job
# control, as `nohup make test &` is). An ignored signal stays ignored across exec, so every
# child a test interrupts with SIGINT would ignore it and the test would fail for the runner's
# sake; a handled signal is reset to the default at exec, as a terminal's child has it.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from host_sim.sil import params as params_mod  # noqa: E402
from host_sim.sil import scenario as scenario_mod  # noqa: E402

PAPER_SCENARIO = REPO / "host_sim" / "scenarios" / "paper.toml"
PAPER_TRAINING = REPO / "host_sim" / "scenarios" / "paper_train.toml"
PAPER_PARAMS = REPO / "host_sim" / "scenarios" / "paper_params.json"
BUILD = REPO / "build" / "host"
SHIM, HUB = BUILD / "canshim.so", BUILD / "canshim_hub"


def can_unshare() -> bool:
    """Whether this process may make a private network namespace (root and unshare -n): what
    the tests over the CAN-socket stand-in (tools/canshim) need."""
    import os
    import shutil
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        return False
    return subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0


@pytest.fixture(scope="session", autouse=True)
def built() -> Path:
    """Make sure the host artefacts exist (make is a no-op when they are current)."""
    subprocess.run(["make", "-s", "-C", str(REPO), "all"], check=True, stdout=subprocess.DEVNULL)
    return BUILD


@pytest.fixture(scope="session")
def paper_scenario() -> scenario_mod.Scenario:
    """The shipped paper scenario."""
    return scenario_mod.load(PAPER_SCENARIO)


@pytest.fixture()
def paper_params() -> dict:
    """A fresh copy of the shipped paper parameters."""
    return params_mod.load(PAPER_PARAMS)
