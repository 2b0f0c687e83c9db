"""Real-time settings for the plant's loop, where the system permits them, said plainly when
it does not: SCHED_FIFO below the firmware, locked memory, 1 ns timer slack, and the garbage
collector frozen and disabled while the loop runs (a collection takes milliseconds).
"""
from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import gc
import os
from collections.abc import Iterator

FIRMWARE_PRIORITY = 50            # hal/linux: hal_realtime_setup(50)
PLANT_PRIORITY = FIRMWARE_PRIORITY - 10
MCL_CURRENT, MCL_FUTURE = 1, 2
PR_SET_TIMERSLACK, PR_GET_TIMERSLACK = 29, 30


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)


@contextlib.contextmanager
def realtime(priority: int = PLANT_PRIORITY) -> Iterator[dict[str, str]]:
    """Apply the settings for the duration of the block; yields {setting: what happened},
    each value "on" or why it is off. Everything is undone on exit."""
    got: dict[str, str] = {}
    libc = _libc()
    old_policy = os.sched_getscheduler(0)
    old_param = os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        got["SCHED_FIFO"] = f"on (priority {priority}, below the firmware's {FIRMWARE_PRIORITY})"
    except OSError as exc:
        got["SCHED_FIFO"] = f"not permitted ({exc.strerror}): the plant competes with others"
    locked = libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0
    got["mlockall"] = "on" if locked else \
        f"not permitted ({os.strerror(ctypes.get_errno())}): page faults can stall the loop"
    old_slack = libc.prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0)
    slack = libc.prctl(PR_SET_TIMERSLACK, 1, 0, 0, 0) == 0
    got["timer slack"] = "1 ns" if slack else \
        f"unchanged ({os.strerror(ctypes.get_errno())}), default 50 us"
    gc_was = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    got["garbage collector"] = "frozen and disabled in the loop"
    try:
        yield got
    finally:
        if gc_was:
            gc.enable()
        gc.unfreeze()
        if slack and old_slack > 0:
            libc.prctl(PR_SET_TIMERSLACK, old_slack, 0, 0, 0)
        if locked:
            libc.munlockall()
        with contextlib.suppress(OSError):
            os.sched_setscheduler(0, old_policy, old_param)


@contextlib.contextmanager
def none() -> Iterator[dict[str, str]]:
    """No real-time settings (asked for): says so."""
    yield {k: "off (not asked for)" for k in ("SCHED_FIFO", "mlockall", "timer slack",
                                              "garbage collector")}


def describe(got: dict[str, str]) -> str:
    """One line: the settings and what happened to each."""
    return "; ".join(f"{k}: {v}" for k, v in got.items())
