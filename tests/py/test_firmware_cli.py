"""build/host/firmware's command line: every number checked, getopt_long forms, --version,
--check. None of these needs a CAN bus: each is decided before the channel is opened."""
from __future__ import annotations

import subprocess

import pytest

from conftest import BUILD, PAPER_PARAMS

FIRMWARE = BUILD / "firmware"


def _fw(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(FIRMWARE), *args], capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize("option, value", [
    ("--duration", "abc"), ("--duration", "nan"), ("--duration", "inf"), ("--duration", "-1"),
    ("--duration", "1e300"), ("--duration", "5s"), ("--duration", ""),
    ("--rate", "abc"), ("--rate", "0"), ("--rate", "-5"), ("--rate", "1e300"),
    ("--rate", "nan"), ("--rate", "100001"),
    ("--lockstep-timeout-ms", "0"), ("--lockstep-timeout-ms", "inf"),
    ("--lockstep-timeout-ms", "1e12"), ("--bitrate", "fast"), ("--bitrate", "5"),
])
def test_bad_numbers_are_usage_errors(option: str, value: str) -> None:
    proc = _fw("-c", "vcan0", "--params", str(PAPER_PARAMS), option, value)
    assert proc.returncode == 2, proc.stderr
    assert f"{option} '{value}': expected a number in" in proc.stderr


@pytest.mark.parametrize("args, message", [
    (["--params"], "option '--params' needs a value"),
    (["--frobnicate"], "unknown option '--frobnicate'"),
    (["-c", "vcan0"], "--params is required"),
    (["--params", str(PAPER_PARAMS)], "-c/--channel is required"),
    (["-i", "pcan", "-c", "x", "--params", str(PAPER_PARAMS)], "SocketCAN only"),
    (["-c", "vcan0", "--params", str(PAPER_PARAMS), "extra"], "unexpected argument 'extra'"),
])
def test_usage_errors_say_what_is_wrong(args: list[str], message: str) -> None:
    proc = _fw(*args)
    assert proc.returncode == 2
    assert message in proc.stderr


def test_equals_form_and_aliases_reach_the_bus() -> None:
    """--opt=value and --can (the old name) parse; the run then needs SocketCAN (exit 3)."""
    for args in (["--channel=nosuch0", "--rate=500", f"--params={PAPER_PARAMS}"],
                 ["--can", "nosuch0", "--params", str(PAPER_PARAMS), "--duration=0.5"],
                 ["-i", "socketcan", "-c", "nosuch0", "-p", str(PAPER_PARAMS), "-b", "500000"]):
        proc = _fw(*args)
        assert proc.returncode == 3, proc.stderr
        assert "SocketCAN" in proc.stderr or "no CAN interface" in proc.stderr


def test_a_rate_the_microsecond_timer_cannot_count_is_refused() -> None:
    proc = _fw("-c", "vcan0", "--params", str(PAPER_PARAMS), "--rate", "1e-300")
    assert proc.returncode == 2 and "cannot be timed" in proc.stderr


def test_ctl_bench_checks_its_step_count() -> None:
    for bad in ("abc", "0", "-3", "5x", "99999999999"):
        proc = subprocess.run([str(BUILD / "ctl_bench"), "--steps", bad, str(PAPER_PARAMS)],
                              capture_output=True, text=True, timeout=30)
        assert proc.returncode == 2 and f"--steps '{bad}'" in proc.stderr


def test_version_and_help() -> None:
    proc = _fw("--version")
    assert proc.returncode == 0 and proc.stdout.startswith("firmware (rbfctl) 0.")
    proc = _fw("--help")
    assert proc.returncode == 0 and "--lockstep-timeout-ms" in proc.stdout


def test_check_validates_without_a_bus(tmp_path) -> None:
    proc = _fw("--check", "--params", str(PAPER_PARAMS))
    assert proc.returncode == 0 and "accepted: order 2" in proc.stdout
    # a period below the microsecond time base used to round to 0 and spin at 100% CPU
    bad = tmp_path / "p.json"
    bad.write_text(PAPER_PARAMS.read_text().replace('"ts_s": 0.001', '"ts_s": 4e-07'))
    proc = _fw("--check", "--params", str(bad))
    assert proc.returncode == 1
    assert "ts_s: period ts_s must be in [1e-6, 3600] s" in proc.stderr


@pytest.mark.parametrize("args, message", [
    (["--cpu", "1024"], "--cpu '1024': expected a number in"),
    (["--cpu", "-1"], "--cpu '-1': expected a number in"),
    (["--cpu", "1000"], "--cpu: CPU 1000 is not one this process may use (allowed: "),
    (["--spin-us", "500"], "--spin-us 500 must be less than half the period (1000 us)"),
    (["--spin-us", "x"], "--spin-us 'x': expected a number in"),
])
def test_cpu_and_spin_are_checked_before_the_bus(args: list[str], message: str) -> None:
    """A CPU this process may not use, or a busy-wait of half a period or more (the paper's
    1 kHz), is a usage error naming what is allowed, before any channel is opened."""
    proc = _fw("-c", "nosuch0", "--params", str(PAPER_PARAMS), *args)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr


def test_a_spin_that_fits_the_period_reaches_the_bus() -> None:
    """At 100 Hz a 4 ms busy-wait fits (less than half of 10 ms): the run goes on to open
    the channel (exit 3 here, there is none); in lockstep the spin has no timer to serve."""
    for args in (["--rate", "100", "--spin-us", "4000", "--cpu", "0"],
                 ["--lockstep", "--spin-us", "900000"]):
        proc = _fw("-c", "nosuch0", "--params", str(PAPER_PARAMS), *args)
        assert proc.returncode == 3, proc.stderr
