"""`python -m host_sim bench`: SIL, numpy-law and campaign benchmarks (figures printed)."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from host_sim.cli.common import DEFAULT_SCENARIO, count


def add_parser(sub: Any) -> None:
    """The bench command."""
    p = sub.add_parser("bench", help="SIL and numpy-law benchmarks (figures printed)",
                       description="Time the paper scenario in SIL (wall time, real-time "
                                   "factor) and the numpy law against the C core.")
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario TOML")
    p.add_argument("--repeat", type=count(1, 1000), default=3,
                   help="repetitions, best is reported")
    p.add_argument("--campaign-runs", type=count(0, 1_000_000), default=10_000,
                   help="runs of the paper-length campaign on 2 workers (default 10000, "
                        "about a minute; 0 skips it)")
    p.add_argument("--scaling-runs", type=count(0, 1_000_000), default=4_000,
                   help="runs timed on 1 and on 2 workers for the speed-up (default 4000; "
                        "0 skips it)")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """The benchmarks' figures, printed."""
    from host_sim.bench.sil_bench import main
    return main(Path(a.scenario), a.repeat, a.campaign_runs, a.scaling_runs)
