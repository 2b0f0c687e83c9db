"""`python -m host_sim campaign`: a robustness campaign on Dask."""
from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path
from typing import Any

from host_sim.cli.common import count, percent

REQUIRE_PCT = 99.0  # the default lower bound of the pass rate a campaign must show


def add_parser(sub: Any) -> None:
    """The campaign command."""
    p = sub.add_parser("campaign", help="a robustness campaign: many runs over the "
                                        "uncertainty, on Dask",
                       description="Sample plants, initial states and disturbances from a "
                                   "campaign file, run them as batches on Dask workers, and "
                                   "write runs.parquet, a report with the success rate and "
                                   "its Clopper-Pearson 95% bound, and the worst runs as "
                                   "replayable scenarios.")
    p.add_argument("file", help="campaign TOML (e.g. host_sim/campaigns/paper.toml)")
    p.add_argument("--runs", type=count(1, 1_000_000), help="instead of the file's runs")
    where = p.add_mutually_exclusive_group()
    cores = len(os.sched_getaffinity(0))
    where.add_argument("--workers", type=count(1, 256), default=cores,
                       help="worker processes of the embedded cluster (default: one per "
                       f"core this process may use, {cores} here)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask scheduler (tcp://host:port) instead")
    p.add_argument("--chunk", type=count(1, 100_000), metavar="RUNS",
                   help="runs per chunk (default: up to 1000, at least two chunks per "
                        "worker); Ctrl-C loses at most the chunks in flight")
    p.add_argument("--require", type=percent, default=REQUIRE_PCT / 100.0, metavar="PCT",
                   help="accept the campaign only if the lower end of its pass rate's "
                        "Clopper-Pearson 95%% interval is at least PCT %% (default "
                        f"{REQUIRE_PCT:g}; 0 accepts any); exit 3 if not. 1,000 runs that "
                        "all pass show 99.63 %%, 300 show 98.78 %%")
    p.add_argument("-o", "--out", help="output folder (default out/campaign/NAME)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Run the campaign; exit 3 when it is not accepted (--require), 128 + N when signal N
    stopped it (the finished chunks kept)."""
    from host_sim.support.interrupt import signals_flagged
    with signals_flagged() as flag:  # from here on a signal stops it with a report
        from host_sim.campaign import draws, engine
        c = draws.load(a.file)
        if a.runs is not None:
            c["runs"] = a.runs
        out = Path(a.out or f"out/campaign/{c['name']}")
        s = engine.run(c, out, workers=a.workers, scheduler=a.scheduler,
                       progress=not a.quiet, chunk=a.chunk, require=a.require or None,
                       flag=flag)
    lo, hi = s["clopper_pearson_95"]
    if s["interrupted_by"]:
        print(f"campaign {s['name']}: interrupted by {s['interrupted_by']} after "
              f"{s['runs'] + s['not_plants']} of {s['runs_planned']} runs; report "
              f"{out / 'report.md'}", file=sys.stderr)
    print(f"campaign {s['name']}: {s['passed']} of {s['runs']} runs passed "
          f"({100 * (s['success_rate'] or 0):.2f}%, 95% [{100 * lo:.2f}%, {100 * hi:.2f}%]) in "
          f"{s['wall_s']:.1f} s on {s['workers']} workers; report {out / 'report.md'}")
    if s["not_plants"]:
        print(f"campaign {s['name']}: {s['not_plants']} draws were not plants the law can "
              "control (g zero or of the other sign, or f or g not finite, in the operating "
              "region): not run, not in the rate; see the report", file=sys.stderr)
    if s["failed_by"]:
        print(f"campaign {s['name']}: the failed runs, by criterion: " + ", ".join(
            f"{k} {v}" for k, v in s["failed_by"].items()), file=sys.stderr)
    if s["interrupted_by"]:
        return 128 + int(signal.Signals[s["interrupted_by"]])
    if a.require:
        from host_sim.campaign.report import acceptance
        print(f"campaign {s['name']}: {acceptance(lo, a.require)[1]} (--require)")
    return 0 if s["accepted"] else 3
