"""`python -m host_sim check`: a PARAMS.json judged by the firmware's own loader."""
from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> None:
    """The check command."""
    p = sub.add_parser("check", help="validate a PARAMS.json with the firmware's own loader",
                       description="Load PARAMS.json through the firmware's C loader and "
                                   "ctl_validate(); prints the error naming the field if bad.")
    p.add_argument("params", help="PARAMS.json")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """The verdict, and the design check's warnings."""
    from host_sim.design.gain_check import gain_warnings
    from host_sim.sil import params
    p = params.load(a.params)  # strict JSON, the schema, then the firmware's own loader
    print(f"{a.params}: accepted by the schema and the firmware loader: order {p['order']}, "
          f"f {len(p['f']['centres'])} + 1 and g {len(p['g']['centres'])} + 1 estimates, "
          f"ts_s {p['ts_s']} s")
    for w in gain_warnings(p):
        print(f"warning: {w}")
    return 0
