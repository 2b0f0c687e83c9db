"""The host tools and tools/setup.sh do what their options say: ctl_replay and ctl_bench print
the project's version (firmware/version.h, as firmware --version) and their usage, and refuse
an unknown option; tools/setup.sh --help says what it does and installs nothing."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from conftest import BUILD, REPO

VERSION = re.search(r'#define RBFCTL_VERSION "([^"]+)"',
                    (REPO / "firmware" / "version.h").read_text()).group(1)
SETUP = REPO / "tools" / "setup.sh"


@pytest.mark.parametrize("tool", ["ctl_replay", "ctl_bench", "firmware"])
@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version_is_the_projects(tool: str, flag: str) -> None:
    r = subprocess.run([str(BUILD / tool), flag], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"{tool} (rbfctl) {VERSION}\n"


@pytest.mark.parametrize("tool", ["ctl_replay", "ctl_bench"])
def test_help_prints_the_usage(tool: str) -> None:
    r = subprocess.run([str(BUILD / tool), "--help"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and r.stdout.startswith(f"usage: {tool} ")
    assert "--version" in r.stdout and "PARAMS.json" in r.stdout


@pytest.mark.parametrize("args", [["--bogus"], ["--steps"], ["a.json", "b.json"]])
def test_ctl_bench_refuses_bad_usage(args: list[str]) -> None:
    r = subprocess.run([str(BUILD / "ctl_bench"), *args], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith("ctl_bench: ") and "ctl_bench --help" in r.stderr


def test_ctl_replay_refuses_an_unknown_option() -> None:
    r = subprocess.run([str(BUILD / "ctl_replay"), "--bogus"], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 2 and "unknown option '--bogus'" in r.stderr


def _setup(tmp_path: Path, *args: str) -> tuple[subprocess.CompletedProcess, str]:
    """tools/setup.sh with every installer on PATH replaced by a stub that notes its call."""
    stubs, log = tmp_path / "bin", tmp_path / "calls"
    stubs.mkdir()
    log.write_text("")
    for name in ("apt-get", "sudo", "dpkg-query", "python3", "make", "pip", "modprobe", "ip"):
        stub = stubs / name
        stub.write_text(f'#!/bin/sh\necho "{name} $*" >> {log}\n')
        stub.chmod(0o755)
    env = {**os.environ, "PATH": f"{stubs}:{os.environ['PATH']}", "PYTHON": str(stubs / "python3")}
    r = subprocess.run(["bash", str(SETUP), *args], capture_output=True, text=True, env=env,
                       cwd=tmp_path, timeout=30)
    return r, log.read_text()


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_setup_help_says_what_it_does_and_installs_nothing(tmp_path: Path, flag: str) -> None:
    r, calls = _setup(tmp_path, flag)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("usage: tools/setup.sh ")
    for said in ("--no-apt", "requirements.txt", ".venv", "make all", "libcmocka-dev"):
        assert said in r.stdout, said
    assert calls == ""


def test_setup_refuses_an_unknown_option(tmp_path: Path) -> None:
    r, calls = _setup(tmp_path, "--no-apt", "--bogus")
    assert r.returncode == 2 and "unknown option --bogus" in r.stderr
    assert calls == ""
