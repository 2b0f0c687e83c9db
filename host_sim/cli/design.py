"""`python -m host_sim design`: a checked controller from a plant file."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> None:
    """The design command."""
    p = sub.add_parser("design", help="a controller from a plant file: train, check, SIL run",
                       description="Train the RBF networks and boxes from a plant file's "
                                   "ranges, check the design, write a complete PARAMS.json "
                                   "and a scenario, run SIL on the nominal plant and report "
                                   "whether the plant's tracking target holds (exit 3 if not).")
    p.add_argument("plant", help="a plant file, or a library plant's name (host_sim plants)")
    p.add_argument("-o", "--out", help="output folder (default out/design/NAME)")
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
    if not s["target_met"]:
        print("why (the dominant cause first):")
        for c in s["causes"]:
            print(f"  - {c}")
    print(s["line"])
    return 0 if s["target_met"] else 3
