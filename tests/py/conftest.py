"""Shared fixtures: the repository root, a built tree, the paper scenario and its parameters."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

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
