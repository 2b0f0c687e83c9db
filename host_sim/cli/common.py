"""What the subcommands share: argument types whose errors say what is wrong, and the report
of a run a signal ended."""
from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable
from pathlib import Path

from host_sim.support.paths import PAPER_SCENARIO, PAPER_TRAINING

DEFAULT_SCENARIO = PAPER_SCENARIO  # the defaults of the commands that take a scenario
DEFAULT_TRAINING = PAPER_TRAINING


def number(lo: float, hi: float) -> Callable[[str], float]:
    """An argparse type: a finite number in (lo, hi], with an error that says so."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
        if not (lo < v <= hi):  # NaN fails too
            raise argparse.ArgumentTypeError(f"{text} is outside ({lo:g}, {hi:g}]")
        return v
    return parse


def count(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [lo, hi], with an error that says so."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} is outside {lo}..{hi}")
        return v
    return parse


def percent(text: str) -> float:
    """An argparse type: a percentage 0..100 (a trailing % allowed), as a fraction."""
    try:
        v = float(text.strip().removesuffix("%"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a percentage") from None
    if not 0.0 <= v <= 100.0:  # NaN fails too
        raise argparse.ArgumentTypeError(f"{text} is outside 0..100 %")
    return v / 100.0


def cpu_or_none(text: str) -> str:
    """An argparse type: a CPU number 0..1023, or none."""
    if text == "none":
        return text
    return str(count(0, 1023)(text))


def log_formats(text: str) -> tuple[str, ...]:
    """An argparse type: a comma list of bus log formats."""
    names = [x.strip().lower().lstrip(".") for x in text.split(",") if x.strip()]
    bad = [n for n in names if n not in ("log", "asc", "blf", "mf4")]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"'{text}': expected a comma list of log, asc, blf, "
                                         "mf4")
    return tuple("." + n for n in names)


def can_id(text: str) -> int:
    """An argparse type: an 11-bit CAN identifier (decimal or 0x hexadecimal)."""
    try:
        v = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a CAN identifier") from None
    if not 0 <= v <= 0x7FF:
        raise argparse.ArgumentTypeError(f"{text}: an 11-bit identifier is 0..0x7FF")
    return v


def report_interruption(case: str, done: int, planned: int, signame: str,
                        paths: list[Path]) -> int:
    """Say where a signal stopped a run and what it left; the exit status 128 + signal."""
    print(f"host_sim: case {case} interrupted by {signame} at step {done} of {planned}; "
          f"partial result: {', '.join(str(p) for p in paths)}", file=sys.stderr)
    return 128 + int(signal.Signals[signame])
