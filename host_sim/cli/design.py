"""`python -m host_sim design`: a checked controller from a plant file."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from host_sim.cli.common import count


def add_parser(sub: Any) -> None:
    """The design command."""
    p = sub.add_parser("design", help="a controller from a plant file: train, check, SIL run",
                       description="Train the RBF networks and boxes from a plant file's "
                                   "ranges, check the design, write a complete PARAMS.json "
                                   "and a scenario, run SIL on the nominal plant and report "
                                   "whether the plant's tracking target holds (exit 3 if not).")
    p.add_argument("plant", help="a plant file, or a library plant's name (host_sim plants)")
    p.add_argument("-o", "--out", help="output folder (default out/design/NAME)")
    p.add_argument("--campaign", type=count(1, 1_000_000), metavar="RUNS",
                   help="then run RUNS SIL runs over the plant file's a-priori ranges (a "
                        "campaign, docs/campaigns.md; 1,000 runs that all pass show a 95%% "
                        "lower bound of 99.63%%): the report gets the pass rate, and the "
                        "exit status is 3 when it is not accepted (--require 99)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress output (warnings and the verdict still print)")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Design; exit 3 when the plant file's target is missed."""
    from host_sim.design.designer import design
    from host_sim.plant.plantfile import find
    model = find(a.plant)
    s = design(model, Path(a.out or f"out/design/{model.name}"), progress=not a.quiet)
    for w in s["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    print(f"wrote {s['params']}, {s['scenario']} and the report "
          f"{Path(s['params']).parent / (model.name + '_design.md')}")
    accepted = True
    if a.campaign:
        accepted = _campaign(model.name, Path(s["params"]).parent, a.campaign, not a.quiet)
    if not s["target_met"]:
        print("why (the dominant cause first):")
        for c in s["causes"]:
            print(f"  - {c}")
    print(s["line"])
    return 0 if s["target_met"] and accepted else 3


def _campaign(name: str, out: Path, runs: int, progress: bool) -> bool:
    """The design over its plant file's ranges: a campaign file beside the design, run,
    and its pass rate added to the report; True when accepted (the default --require)."""
    from host_sim.campaign import draws, engine
    from host_sim.campaign.report import acceptance
    from host_sim.cli.campaign import REQUIRE_PCT
    from host_sim.support.atomic import write_text_atomic
    path = out / f"{name}_campaign.toml"
    write_text_atomic(path, f'# Written by host_sim design --campaign: {name}\'s design over '
                            "the plant file's a-priori ranges\n"
                            f'name = "{name}"\nscenario = "{name}_scenario.toml"\n'
                            f'case = "design"\nruns = {runs}\nseed = 1\n')
    c = draws.load(path)
    res = engine.run(c, out / "campaign", progress=progress, require=REQUIRE_PCT / 100.0)
    lo, hi = res["clopper_pearson_95"]
    line = (f"campaign over the ranges: {res['passed']} of {res['runs']} runs passed, 95% "
            f"[{100 * lo:.2f}%, {100 * hi:.2f}%]: "
            f"{acceptance(lo, REQUIRE_PCT / 100.0)[1]}")
    print(line)
    report = out / f"{name}_design.md"
    write_text_atomic(report, report.read_text(encoding="utf-8") + "\n## Campaign over the "
                      f"ranges\n\n{line} ({path.name}; [its report](campaign/report.md))\n")
    return bool(res["accepted"])
