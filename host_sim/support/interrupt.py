"""Interruptions: SIGINT, SIGTERM and SIGHUP end a run the same way, with a partial result.

While `signals_interrupt()` is active, SIGTERM (what kill and CI time-outs send) and SIGHUP
raise Interrupted in the main thread, as SIGINT raises KeyboardInterrupt. Long loops catch
both with INTERRUPTIONS, keep what they have, and the command line exits with
128 + the signal number (130 for Ctrl-C, 143 for SIGTERM) after saying where it stopped.
"""
from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from types import FrameType


class Interrupted(BaseException):
    """A run stopped by a signal; signum says which. A BaseException, as KeyboardInterrupt is,
    so that no `except Exception` on the way swallows it."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


INTERRUPTIONS = (KeyboardInterrupt, Interrupted)


def signal_of(exc: BaseException) -> int:
    """The signal number behind an interruption (SIGINT for KeyboardInterrupt)."""
    return exc.signum if isinstance(exc, Interrupted) else int(signal.SIGINT)


def signal_name(exc: BaseException) -> str:
    """'SIGINT', 'SIGTERM', ... for an interruption."""
    return signal.Signals(signal_of(exc)).name


def exit_status(exc: BaseException) -> int:
    """The conventional exit status of a process ended by the interruption's signal."""
    return 128 + signal_of(exc)


def _raise(signum: int, _frame: FrameType | None) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def signals_interrupt() -> Iterator[None]:
    """SIGTERM and SIGHUP raise Interrupted inside the block (SIGINT raises as usual)."""
    old = {s: signal.signal(s, _raise) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def signals_deferred() -> Iterator[list[int]]:
    """Inside the block (clean-up that must finish: stopping children, writing results),
    SIGINT, SIGTERM and SIGHUP are noted, not acted on; the list holds what arrived."""
    seen: list[int] = []
    sigs = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    old = {s: signal.signal(s, lambda n, _f: seen.append(n)) for s in sigs}
    try:
        yield seen
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class Flag:
    """The first of SIGINT, SIGTERM and SIGHUP that arrived while signals_flagged() was
    active (signum None: none yet). True once one has arrived."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __bool__(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str | None:
        """'SIGINT', 'SIGTERM', ... or None."""
        return None if self.signum is None else signal.Signals(self.signum).name

    def note(self, signum: int, _frame: FrameType | None = None) -> None:
        """A signal handler: keep the first signal, raise nothing. A second one (the code
        did not get to its next poll, or a library hangs in its shutdown) ends the process
        at once, by that signal's default action, after saying so."""
        if self.signum is None:
            self.signum = signum
            return
        import os
        import sys
        try:
            os.write(sys.stderr.fileno(), f"host_sim: {signal.Signals(signum).name} again: "
                     "stopping now, without the rest of the clean-up\n".encode())
        except (OSError, ValueError):
            pass
        signal.signal(signum, signal.SIG_DFL)
        signal.raise_signal(signum)


@contextlib.contextmanager
def signals_flagged(flag: Flag | None = None) -> Iterator[Flag]:
    """Inside the block SIGINT, SIGTERM and SIGHUP only set the flag, which the code polls.
    For code that runs other libraries' callbacks (Dask's event loop, the garbage collector's
    callbacks): an exception raised by a handler inside a gc callback or a finaliser is
    printed as "Exception ignored" and lost, so nothing is raised at all. Outside the main
    thread (no handlers can be set there) the flag is only what the caller sets."""
    import threading
    flag = flag if flag is not None else Flag()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return
    sigs = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    old = {s: signal.signal(s, flag.note) for s in sigs}
    try:
        yield flag
    finally:
        for s, h in old.items():
            signal.signal(s, h)
