"""Command line: python -m host_sim {train,run,paper,check,bench} ... (see --help)."""
from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path

from . import __version__
from .atomic import output_dir, write_text_atomic


def _cmd_train(a: argparse.Namespace) -> int:
    from . import params, plots, rbf_train
    tr = rbf_train.train(rbf_train.load_training_file(a.training_file), a.training_file)
    if Path(a.output).is_dir():
        raise ValueError(f"{a.output}: is a folder; -o names the PARAMS.json file to write")
    from .design import gain_warnings
    params.save(tr.params, a.output)
    print(f"wrote {a.output}: f network {len(tr.params['f']['centres'])} neurons + bias, "
          f"fit RMS error {tr.rms_error:.4f} (max {tr.max_error:.4f})")
    for w in gain_warnings(tr.params):
        print(f"warning: {w}")
    if a.plots:
        out = output_dir(a.plots)
        for p in plots.fig_training(tr, out):
            print(f"wrote {p}")
    return 0


def _make_factory(kind: str):
    if kind == "sil":
        from .sil import SilController
        return SilController
    from .reference_law import NumpyController
    return NumpyController


def _cmd_run(a: argparse.Namespace) -> int:
    from . import params, plots, scenario
    from .metrics import markdown_table, run_metrics
    from .runner import run_case
    sc = scenario.load(a.scenario)
    base = params.load(a.params) if a.params else sc.params()
    cases = [sc.case(n) for n in a.case] if a.case else sc.cases
    out = output_dir(a.out)
    rows = []
    for case in cases:
        print(f"case {case.name}: {case.title}", file=sys.stderr)
        r = run_case(sc, case, _make_factory(a.controller), params=base,
                     progress=not a.quiet)
        paths = r.save(out)
        if r.interrupted:
            return _report_interruption(case.name, len(r.t), r.steps_planned, r.interrupted,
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


def _report_interruption(case: str, done: int, planned: int, signame: str,
                         paths: list[Path]) -> int:
    """Say where a signal stopped a run and what it left; the exit status 128 + signal."""
    import signal
    print(f"host_sim: case {case} interrupted by {signame} at step {done} of {planned}; "
          f"partial result: {', '.join(str(p) for p in paths)}", file=sys.stderr)
    return 128 + int(signal.Signals[signame])


def _cmd_paper(a: argparse.Namespace) -> int:
    from .paper import PaperInterrupted, reproduce
    try:
        report = reproduce(output_dir(a.out), Path(a.scenario), Path(a.training),
                           progress=not a.quiet)
    except PaperInterrupted as exc:
        r = exc.result
        return _report_interruption(r.case, len(r.t), r.steps_planned, str(r.interrupted),
                                    exc.paths)
    print((Path(a.out) / "metrics.md").read_text(encoding="utf-8"))
    return 0 if all(c["holds"] for c in report["claims"].values()) else 3


def _cmd_hil(a: argparse.Namespace) -> int:
    import numpy as np

    from . import params, scenario
    from .canbus import open_bus
    from .hil import Bus, run_hil, summary, where_measured
    from .runner import run_case
    from .sil import SilController
    sc = scenario.load(a.scenario)
    base = params.load(a.params) if a.params else sc.params()
    cases = [sc.case(n) for n in a.case] if a.case else [sc.case("adapt_sw")]
    out = output_dir(a.out)
    bus = Bus(channel=a.channel, interface=a.interface, bitrate=a.bitrate)
    open_bus(bus.channel, bus.interface, bus.bitrate).shutdown()  # fails here without a bus
    status = 0
    print(f"measured on: {where_measured()}")
    for case in cases:
        for mode in a.mode:
            print(f"hil {mode} {case.name}: {case.title} on {a.channel}", file=sys.stderr)
            r = run_hil(sc, case, bus, mode, out, params=base, steps=a.steps,
                        progress=not a.quiet, rate_hz=a.rate, record=not a.no_bus_log,
                        plant_rt=not a.plant_no_rt,
                        log_formats=a.log_formats,
                        firmware_args=(["--xcp-secret-file", a.xcp_secret_file]
                                       if a.xcp_secret_file else [])
                        + (["--xcp-max-load", f"{a.xcp_max_load:g}"] if a.xcp_max_load
                           else [])
, cpu=a.cpu,
                        spin_us=a.spin_us)
            if r.interrupted:
                return _report_interruption(f"{case.name} ({mode})", len(r.t), r.steps_planned,
                                            r.interrupted, [out / f"{r.stem}.csv",
                                                            out / f"{r.stem}.json"])
            s = summary(r)
            line = (f"  {mode}: {s['steps']} steps in {s['wall_s']:.1f} s "
                    f"({s['round_trips_per_s']:.0f}/s), RMS S {s['rms_S']}, peak |S| "
                    f"{s['peak_abs_S']}")
            if s["latency_ms"]:
                line += (f", latency p50 {s['latency_ms']['p50']:.3f} ms p99 "
                         f"{s['latency_ms']['p99']:.3f} ms max {s['latency_ms']['max']:.3f} ms")
            fw = s["firmware"]
            line += (f"; firmware: {fw.get('controlled')} controlled, rejected frames crc "
                     f"{fw.get('bad_crc')} counter {fw.get('bad_counter')} value "
                     f"{fw.get('bad_value')}, stale faults {fw.get('stale_faults')}")
            if mode == "realtime":
                line += (f", firmware loop late p50/p99/max {fw.get('late_p50_us')}/"
                         f"{fw.get('late_p99_us')}/{fw.get('late_max_us')} us, deadline misses "
                         f"{fw.get('deadline_misses')}, plant missed {s['plant_missed_deadlines']}"
                         f", {s['uncontrolled_periods_after_start']} periods after the first "
                         f"not controlled, plant cpu {s['plant_cpu_percent']:.1f} %")
            print(line)
            if mode == "realtime" and not a.quiet:
                print("  real-time settings: " + "; ".join(
                    f"{k}: {v}" for k, v in s["plant_rt_settings"].items()))
            if a.compare_sil and (mode == "lockstep" or (
                    r.controlled is not None and bool(np.all(r.controlled[1:])))):
                ref = run_case(sc, case, SilController, params=base)
                k = len(r.t)
                dx = float(np.max(np.abs(r.x - ref.x[:k])))
                du = float(np.max(np.abs(r.u - ref.col("u")[:k])))
                same = dx == 0.0 and du == 0.0
                print(f"  {mode} vs SIL over {k} steps: max |dx| {dx:g}, max |du| {du:g}: "
                      f"{'identical' if same else 'DIFFERENT'}")
                status = status or (0 if same else 4)
    return status


def _cpu_or_none(text: str) -> str:
    """A CPU number 0..1023, or none."""
    if text == "none":
        return text
    return str(_count(0, 1023)(text))


def _cmd_rtbench(a: argparse.Namespace) -> int:
    from .rtbench import main as rtbench_main
    return rtbench_main(a.transport or ["canshim", "vcan"], a.seconds, a.lockstep_steps,
                        inside_ns=a.inside, cpu=None if a.cpu == "none" else int(a.cpu),
                        spin_us=a.spin_us)


def _cmd_check(a: argparse.Namespace) -> int:
    from . import params
    from .design import gain_warnings
    p = params.load(a.params)  # strict JSON, the schema, then the firmware's own loader
    print(f"{a.params}: accepted by the schema and the firmware loader: order {p['order']}, "
          f"f {len(p['f']['centres'])} + 1 and g {len(p['g']['centres'])} + 1 estimates, "
          f"ts_s {p['ts_s']} s")
    for w in gain_warnings(p):
        print(f"warning: {w}")
    return 0


def _cmd_plants(a: argparse.Namespace) -> int:
    from .plantfile import find, library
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


def _cmd_design(a: argparse.Namespace) -> int:
    from .plant_design import design
    from .plantfile import find
    model = find(a.plant)
    s = design(model, Path(a.out or f"out/design/{model.name}"), progress=not a.quiet)
    print(f"wrote {s['params']}, {s['scenario']} and the report "
          f"{Path(s['params']).parent / (model.name + '_design.md')}")
    print(f"design {model.name}: target {'met' if s['target_met'] else 'missed'} "
          f"({s['figure']})")
    return 0 if s["target_met"] else 3


def _cmd_campaign(a: argparse.Namespace) -> int:
    from . import campaign
    c = campaign.load(a.file)
    if a.runs is not None:
        c["runs"] = a.runs
    out = Path(a.out or f"out/campaign/{c['name']}")
    s = campaign.run(c, out, workers=a.workers, scheduler=a.scheduler, progress=not a.quiet,
                     chunk=a.chunk)
    lo, hi = s["clopper_pearson_95"]
    print(f"campaign {s['name']}: {s['passed']} of {s['runs']} runs passed "
          f"({100 * (s['success_rate'] or 0):.2f}%, 95% [{100 * lo:.2f}%, {100 * hi:.2f}%]) in "
          f"{s['wall_s']:.1f} s on {s['workers']} workers; report {out / 'report.md'}")
    if s["not_plants"]:
        print(f"campaign {s['name']}: {s['not_plants']} draws were not plants the law can "
              "control (g zero or of the other sign, or f or g not finite, in the operating "
              "region): not run, not in the rate; see the report", file=sys.stderr)
    if s["interrupted_by"]:
        import signal
        return 128 + int(signal.Signals[s["interrupted_by"]])
    return 0


def _cmd_bench(a: argparse.Namespace) -> int:
    from .bench import main as bench_main
    return bench_main(Path(a.scenario), a.repeat, a.campaign_runs, a.scaling_runs)


def _number(lo: float, hi: float) -> Callable[[str], float]:
    """An argparse type: a finite number in (lo, hi], with an error that says so."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
        if not (lo < v <= hi):  # NaN fails too
            raise argparse.ArgumentTypeError(f"{text} is outside ({lo:g}, {hi:g}]")
        return v
    return parse


def _count(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [lo, hi], with an error that says so."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} is outside {lo}..{hi}")
        return v
    return parse


def _log_formats(text: str) -> tuple[str, ...]:
    """An argparse type: a comma list of bus log formats."""
    names = [x.strip().lower().lstrip(".") for x in text.split(",") if x.strip()]
    bad = [n for n in names if n not in ("log", "asc", "blf", "mf4")]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"'{text}': expected a comma list of log, asc, blf, "
                                         "mf4")
    return tuple("." + n for n in names)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the tests)."""
    from .paper import DEFAULT_SCENARIO, DEFAULT_TRAINING
    ap = argparse.ArgumentParser(
        prog="python -m host_sim",
        description="Plant emulator and software-in-the-loop driver for the switching robust "
                    "adaptive RBF controller firmware.")
    ap.add_argument("--version", action="version", version=f"host_sim {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("train", help="fit the f network and write PARAMS.json",
                       description="Fit the f network to the initial model by least squares, "
                                   "derive the parameter boxes, and write PARAMS.json.")
    p.add_argument("training_file", help="training TOML (e.g. host_sim/scenarios/paper_train.toml)")
    p.add_argument("-o", "--output", required=True, help="PARAMS.json to write")
    p.add_argument("--plots", metavar="DIR",
                   help="also write Figs. 1-2 (training/learned data) here")
    p.set_defaults(func=_cmd_train)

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
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("paper", help="reproduce the paper's Section 4 (the main job)",
                       description="Train, run the paper's cases, write Figs. 1-5 and the "
                                   "metrics table; exit 3 if a claim does not hold.")
    p.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario TOML")
    p.add_argument("--training", default=str(DEFAULT_TRAINING), help="training TOML")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_paper)

    p = sub.add_parser("hil", help="hardware in the loop: the firmware process over SocketCAN",
                       description="Start build/host/firmware on a SocketCAN channel and run "
                                   "the plant over the bus, in lockstep (the SIL run, number "
                                   "for number) and/or real time. Records the bus (.log, .asc, "
                                   ".blf, .mf4), signals (CSV) and figures into --out. Needs "
                                   "the channel to exist: tools/with-vcan.sh runs a command "
                                   "where vcan0 does.")
    p.add_argument("scenario", nargs="?", default=str(DEFAULT_SCENARIO), help="scenario TOML")
    p.add_argument("--case", action="append", help="case (repeatable; default adapt_sw)")
    p.add_argument("--params", help="PARAMS.json to use instead of the scenario's")
    p.add_argument("-c", "--channel", default="vcan0",
                   help="CAN channel: the SocketCAN interface (default vcan0)")
    p.add_argument("-i", "--interface", default="socketcan",
                   help="python-can interface of the plant side (default socketcan; the "
                        "firmware process speaks SocketCAN)")
    p.add_argument("-b", "--bitrate", type=_count(10_000, 8_000_000), default=None,
                   help="bit/s, for python-can interfaces that set one (SocketCAN's comes "
                        "from 'ip link')")
    p.add_argument("--mode", action="append", choices=("lockstep", "realtime"),
                   help="lockstep and/or realtime (repeatable; default both)")
    p.add_argument("--steps", type=_count(1, 10**9),
                   help="periods to run (default: the whole scenario)")
    p.add_argument("--compare-sil", action="store_true",
                   help="also run SIL and check the lockstep run is identical (exit 4 if not)")
    p.add_argument("--rate", type=_number(0.0, 100_000.0), default=None, metavar="HZ",
                   help="real time: the firmware's tick rate instead of 1/Ts. The plant "
                        "integrates on the firmware's FW_SYNC in the firmware's Ts whatever "
                        "the rate, so a slower rate is the same run, slowed down")
    p.add_argument("--plant-no-rt", action="store_true",
                   help="real time: the plant asks for no SCHED_FIFO, mlockall or timer slack "
                        "(in the emulated kernel a SCHED_FIFO plant delays the kernel's own "
                        "deferred frame delivery; make hil uses this there)")
    p.add_argument("--cpu", type=_count(0, 1023), default=None, metavar="N",
                   help="run the plant and the firmware on CPU N only. They take turns "
                        "(the plant answers FW_SYNC while the firmware sleeps), and a stall "
                        "of that CPU then stops both together instead of one")
    p.add_argument("--spin-us", type=_count(0, 1_000_000), default=0, metavar="US",
                   help="real time: the firmware wakes US microseconds before each tick and "
                        "busy-waits the rest (costs US per period of a core; default 0)")
    p.add_argument("--no-bus-log", action="store_true",
                   help="do not record the bus (the recorder is one more process on the CPUs)")
    p.add_argument("--log-formats", type=_log_formats, default=(".log", ".asc", ".blf", ".mf4"),
                   metavar="LIST", help="bus logs to write, of log,asc,blf,mf4 (default all; "
                                        "the .log is always written, and mf4 costs about "
                                        "50 us a frame)")
    p.add_argument("--xcp-secret-file", metavar="FILE",
                   help="give the firmware this XCP secret (32 hex digits), so that "
                        "`python -m host_sim xcp --secret-file FILE` can calibrate and record "
                        "DAQ while the run goes on")
    p.add_argument("--xcp-max-load", type=_number(0.0, 100.0), metavar="PCT",
                   help="the bus load XCP DAQ may bring the total to (the firmware's default "
                        "90 %%; the paper plant's control traffic alone takes 77 %% of 1 Mbit/s "
                        "at 1 kHz, worst case)")
    p.add_argument("--out", default="out/hil", help="output folder (default out/hil)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_hil)

    p = sub.add_parser("check", help="validate a PARAMS.json with the firmware's own loader",
                       description="Load PARAMS.json through the firmware's C loader and "
                                   "ctl_validate(); prints the error naming the field if bad.")
    p.add_argument("params", help="PARAMS.json")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("plants", help="list the plant library (or describe one plant file)",
                       description="One line per plant of host_sim/plants/: name, order, "
                                   "parameters and the tracking target. With a name or a "
                                   "plant file: its states, parameters, f, g and source.")
    p.add_argument("plant", nargs="?", help="a library plant's name or a plant file")
    p.set_defaults(func=_cmd_plants)

    p = sub.add_parser("design", help="a controller from a plant file: train, check, SIL run",
                       description="Train the RBF networks and boxes from a plant file's "
                                   "ranges, check the design, write a complete PARAMS.json "
                                   "and a scenario, run SIL on the nominal plant and report "
                                   "whether the plant's tracking target holds (exit 3 if not).")
    p.add_argument("plant", help="a plant file, or a library plant's name (host_sim plants)")
    p.add_argument("-o", "--out", help="output folder (default out/design/NAME)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser("campaign", help="a robustness campaign: many runs over the "
                                        "uncertainty, on Dask",
                       description="Sample plants, initial states and disturbances from a "
                                   "campaign file, run them as batches on Dask workers, and "
                                   "write runs.parquet, a report with the success rate and "
                                   "its Clopper-Pearson 95% bound, and the worst runs as "
                                   "replayable scenarios.")
    p.add_argument("file", help="campaign TOML (e.g. host_sim/campaigns/paper.toml)")
    p.add_argument("--runs", type=_count(1, 1_000_000), help="instead of the file's runs")
    where = p.add_mutually_exclusive_group()
    cores = len(os.sched_getaffinity(0))
    where.add_argument("--workers", type=_count(1, 256), default=cores,
                       help="worker processes of the embedded cluster (default: one per "
                       f"core this process may use, {cores} here)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask scheduler (tcp://host:port) instead")
    p.add_argument("--chunk", type=_count(1, 100_000), metavar="RUNS",
                   help="runs per chunk (default: up to 1000, at least two chunks per "
                        "worker); Ctrl-C loses at most the chunks in flight")
    p.add_argument("-o", "--out", help="output folder (default out/campaign/NAME)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_campaign)

    p = sub.add_parser("rtbench", help="real time at 1 kHz and lockstep round trips, per "
                                       "transport (figures printed)",
                       description="Run the firmware's real-time loop against the plant for "
                                   "SECONDS at 1 kHz, then lockstep, on each transport: "
                                   "canshim (a socket-level stand-in for CAN_RAW in a private "
                                   "network namespace, for timing only; needs root) and vcan "
                                   "(where this kernel has vcan0).")
    p.add_argument("--transport", action="append", choices=("canshim", "vcan"),
                   help="repeatable; default both")
    p.add_argument("--seconds", type=_number(0.0, 86_400.0), default=60.0,
                   help="real-time run (default 60)")
    p.add_argument("--lockstep-steps", type=_count(1, 10**7), default=20_000,
                   help="lockstep round trips (default 20000)")
    from .rtbench import default_cpu
    cpu = default_cpu()
    p.add_argument("--cpu", type=_cpu_or_none, default="none" if cpu is None else str(cpu),
                   metavar="N|none",
                   help="run the plant and the firmware on CPU N only, or none (default: "
                        f"the last CPU this process may use when it may use two or more: "
                        f"{'none' if cpu is None else cpu} here)")
    p.add_argument("--spin-us", type=_count(0, 499), default=200, metavar="US",
                   help="the firmware busy-waits the last US microseconds before each tick "
                        "(default 200; 0: it sleeps to the tick)")
    p.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=_cmd_rtbench)

    from .xcp_cli import add_parsers as add_xcp_parsers
    add_xcp_parsers(sub)
    from .monitor import add_parser as add_monitor_parser
    add_monitor_parser(sub)

    p = sub.add_parser("bench", help="SIL and numpy-law benchmarks (figures printed)",
                       description="Time the paper scenario in SIL (wall time, real-time "
                                   "factor) and the numpy law against the C core.")
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario TOML")
    p.add_argument("--repeat", type=_count(1, 1000), default=3,
                   help="repetitions, best is reported")
    p.add_argument("--campaign-runs", type=_count(0, 1_000_000), default=10_000,
                   help="runs of the paper-length campaign on 2 workers (default 10000, "
                        "about a minute; 0 skips it)")
    p.add_argument("--scaling-runs", type=_count(0, 1_000_000), default=4_000,
                   help="runs timed on 1 and on 2 workers for the speed-up (default 4000; "
                        "0 skips it)")
    p.set_defaults(func=_cmd_bench)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status: 0 done, 2 an error (said on stderr), 3 a paper
    claim does not hold, 4 lockstep differs from SIL, 128 + N stopped by signal N (130 for
    Ctrl-C, 143 for SIGTERM) with the partial result saved."""
    from .hil import FirmwareNotAnswering
    from .interrupt import INTERRUPTIONS, exit_status, signal_name, signals_interrupt
    try:
        with signals_interrupt():
            args = build_parser().parse_args(argv)
            if args.command == "hil" and not args.mode:
                args.mode = ["lockstep", "realtime"]
            return int(args.func(args))
    except BrokenPipeError:  # the reader went away (| head): not an error of ours
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except INTERRUPTIONS as exc:
        print(f"host_sim: interrupted by {signal_name(exc)}",
              file=sys.stderr)
        return exit_status(exc)
    except (ValueError, OSError, FloatingPointError, FirmwareNotAnswering) as exc:
        print(f"host_sim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
