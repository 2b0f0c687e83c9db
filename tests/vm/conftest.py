"""The emulated kernel's tests: the signal state every child starts with."""
from __future__ import annotations

import signal

# A runner may start the tests with SIGINT ignored (an asynchronous job of a shell without job
# control, as `nohup make test &` is). An ignored signal stays ignored across exec, so every
# child a test interrupts with SIGINT would ignore it and the test would fail for the runner's
# sake; a handled signal is reset to the default at exec, as a terminal's child has it.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
