"""`python -m host_sim run`: the cases of a scenario in SIL (or with the numpy law)."""
from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from host_sim.cli.common import report_interruption
from host_sim.support.atomic import output_dir, write_text_atomic


def add_parser(sub: Any) -> None:
    """The run command."""
    p = sub.add_parser("run", help="run cases of a scenario in SIL",
                       description="Run the cases of a scenario with the plant in the loop; "
                                   "writes per-case CSVs, a figure per case and metrics.")
    p.add_argument("scenario", help="scenario TOML (e.g. host_sim/scenarios/paper.toml)")
    p.add_argument("--case", action="append", help="case to run (repeatable; default: all)")
    p.add_argument("--params", help="PARAMS.json to use instead of the scenario's")
    p.add_argument("--controller", choices=("sil", "numpy"), default="sil",
                   help="sil: the firmware core in-process (default); numpy: the numpy "
                        "reference implementation of the same law")
    p.add_argument("--out", default="out/run", help="output folder (default out/run)")
    p.add_argument("--no-plots", action="store_true", help="skip the per-case figures")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def controller_factory(kind: str) -> Any:
    """The controller class of --controller: the firmware through SIL, or the numpy law."""
    if kind == "sil":
        from host_sim.sil.native import SilController
        return SilController
    from host_sim.sil.numpy_law import NumpyController
    return NumpyController


def run(a: argparse.Namespace) -> int:
    """Run each case, save its files and figure, print the metrics table."""
    from host_sim.report import plots
    from host_sim.report.metrics import markdown_table, run_metrics
    from host_sim.sil import params, scenario
    from host_sim.sil.runner import run_case
    sc = scenario.load(a.scenario)
    base = params.load(a.params) if a.params else sc.params()
    if a.params:
        sc.check_run(base)  # the run's length and reference at the other file's Ts
    cases = [sc.case(n) for n in a.case] if a.case else sc.cases
    out = output_dir(a.out)
    rows = []
    for case in cases:
        print(f"case {case.name}: {case.title}", file=sys.stderr)
        r = run_case(sc, case, controller_factory(a.controller), params=base,
                     progress=not a.quiet)
        paths = r.save(out)
        if r.interrupted:
            return report_interruption(case.name, len(r.t), r.steps_planned, r.interrupted,
                                       paths)
        if not a.no_plots:
            plots.fig_single(r, out)
        m = run_metrics(r, sc.transient_s)
        rows.append(m)
        print(f"  {case.name}: RMS S {m['rms_S']:.4f}, "
              f"peak |S| {m['peak_abs_S_after_transient']:.4f}"
              f", {r.wall_s:.2f} s wall for {sc.duration_s:g} s simulated", file=sys.stderr)
    write_text_atomic(out / "metrics.json", json.dumps(rows, indent=1) + "\n")
    write_text_atomic(out / "metrics.md", markdown_table(rows, float(base["s_lim"])))
    print(markdown_table(rows, float(base["s_lim"])))
    return 0
