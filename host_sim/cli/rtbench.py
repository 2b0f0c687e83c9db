"""`python -m host_sim rtbench`: real time at 1 kHz and lockstep round trips, per transport."""
from __future__ import annotations

import argparse
from typing import Any

from host_sim.bench.rtbench import default_cpu
from host_sim.cli.common import count, cpu_or_none, number


def add_parser(sub: Any) -> None:
    """The rtbench command."""
    p = sub.add_parser("rtbench", help="real time at 1 kHz and lockstep round trips, per "
                                       "transport (figures printed)",
                       description="Run the firmware's real-time loop against the plant for "
                                   "SECONDS at 1 kHz, then lockstep, on each transport: "
                                   "canshim (a socket-level stand-in for CAN_RAW, on a private "
                                   "bus of tools/with-bus; no root needed) and vcan "
                                   "(where this kernel has vcan0). The real-time line ends "
                                   "with what the machine took in the run's seconds: "
                                   "'lost L periods, machine stalled M ms (steal S %)', M "
                                   "the total lateness "
                                   "of a 1 ms probe beside the run (off the firmware's CPU) "
                                   "over its wake-ups more than 1 ms late, S the CPU time "
                                   "the hypervisor stole (/proc/stat).")
    p.add_argument("--transport", action="append", choices=("canshim", "vcan"),
                   help="repeatable; default both")
    p.add_argument("--seconds", type=number(0.0, 86_400.0), default=60.0,
                   help="real-time run (default 60)")
    p.add_argument("--lockstep-steps", type=count(1, 10**7), default=20_000,
                   help="lockstep round trips (default 20000)")
    cpu = default_cpu()
    p.add_argument("--cpu", type=cpu_or_none, default="none" if cpu is None else str(cpu),
                   metavar="N|none",
                   help="run the plant and the firmware on CPU N only, or none (default: "
                        f"the last CPU this process may use when it may use two or more: "
                        f"{'none' if cpu is None else cpu} here)")
    p.add_argument("--spin-us", type=count(0, 499), default=200, metavar="US",
                   help="the firmware busy-waits the last US microseconds before each tick "
                        "(default 200; 0: it sleeps to the tick)")
    p.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """The benchmark's figures, printed."""
    from host_sim.bench.rtbench import main
    return main(a.transport or ["canshim", "vcan"], a.seconds, a.lockstep_steps,
                inside_ns=a.inside, cpu=None if a.cpu == "none" else int(a.cpu),
                spin_us=a.spin_us)
