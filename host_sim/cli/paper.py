"""`python -m host_sim paper`: the paper's Section 4 reproduced (the main job)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from host_sim.cli.common import DEFAULT_SCENARIO, DEFAULT_TRAINING, report_interruption
from host_sim.support.atomic import output_dir


def add_parser(sub: Any) -> None:
    """The paper command."""
    p = sub.add_parser("paper", help="reproduce the paper's Section 4 (the main job)",
                       description="Train, run the paper's cases, write Figs. 1-5 and the "
                                   "metrics table; exit 3 if a claim does not hold.")
    p.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario TOML")
    p.add_argument("--training", default=str(DEFAULT_TRAINING), help="training TOML")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Reproduce; exit 3 when a claim does not hold."""
    from host_sim.paper.reproduce import MARK, PaperInterrupted, partial_dir, reproduce
    from host_sim.support.interrupt import INTERRUPTIONS

    def where() -> None:
        print(f"host_sim: the interrupted run is in {partial_dir(Path(a.out))} ({MARK} says "
              f"what finished); {a.out} still holds the last complete run", file=sys.stderr)
    try:
        report = reproduce(output_dir(a.out), Path(a.scenario), Path(a.training),
                           progress=not a.quiet)
    except INTERRUPTIONS:  # between cases: main says which signal and exits 128 + N
        where()
        raise
    except PaperInterrupted as exc:
        r = exc.result
        where()
        return report_interruption(r.case, len(r.t), r.steps_planned, str(r.interrupted),
                                   exc.paths)
    print((Path(a.out) / "metrics.md").read_text(encoding="utf-8"))
    return 0 if all(c["holds"] for c in report["claims"].values()) else 3
