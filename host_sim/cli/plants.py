"""`python -m host_sim plants`: the plant library, or what one plant file says."""
from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> None:
    """The plants command."""
    p = sub.add_parser("plants", help="list the plant library (or describe one plant file)",
                       description="One line per plant of host_sim/plants/: name, order, "
                                   "parameters and the tracking target. With a name or a "
                                   "plant file: its states, parameters, f, g and source.")
    p.add_argument("plant", nargs="?", help="a library plant's name or a plant file")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """A line per plant; the details of one."""
    from host_sim.plant.plantfile import find, library
    models = [find(a.plant)] if a.plant else library()
    for m in models:
        print(f"{m.name}: order {m.order}, {len(m.spec.parameters)} parameters, "
              f"target {m.spec.target.text}")
        if a.plant:
            states = ", ".join(f"x{i + 1} {s.name} [{s.unit}] in {s.region}"
                               for i, s in enumerate(m.spec.states))
            print(f"  states: {states}; input {m.spec.input.name} [{m.spec.input.unit}]")
            for k, v in m.spec.parameters.items():
                print(f"  {k} = {v.nominal:g} {v.unit} (range {v.range})")
            if m.f_expr is not None:
                print(f"  f = {m.f_expr}\n  g = {m.g_expr}")
            print(f"  source: {m.spec.source}")
    return 0
