"""`python -m host_sim hil`: the firmware process against the plant over SocketCAN."""
from __future__ import annotations

import argparse
import sys
from typing import Any

from host_sim.cli.common import DEFAULT_SCENARIO, count, log_formats, number, report_interruption
from host_sim.support.atomic import output_dir


def add_parser(sub: Any) -> None:
    """The hil command."""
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
    p.add_argument("-b", "--bitrate", type=count(10_000, 8_000_000), default=None,
                   help="bit/s, for python-can interfaces that set one (SocketCAN's comes "
                        "from 'ip link')")
    p.add_argument("--mode", action="append", choices=("lockstep", "realtime"),
                   help="lockstep and/or realtime (repeatable; default both)")
    p.add_argument("--steps", type=count(1, 10**9),
                   help="periods to run (default: the whole scenario)")
    p.add_argument("--compare-sil", action="store_true",
                   help="also run SIL and check the lockstep run is identical (exit 4 if not)")
    p.add_argument("--rate", type=number(0.0, 100_000.0), default=None, metavar="HZ",
                   help="real time: the firmware's tick rate instead of 1/Ts. The plant "
                        "integrates on the firmware's FW_SYNC in the firmware's Ts whatever "
                        "the rate, so a slower rate is the same run, slowed down")
    p.add_argument("--plant-no-rt", action="store_true",
                   help="real time: the plant asks for no SCHED_FIFO, mlockall or timer slack "
                        "(in the emulated kernel a SCHED_FIFO plant delays the kernel's own "
                        "deferred frame delivery; make hil uses this there)")
    p.add_argument("--cpu", type=count(0, 1023), default=None, metavar="N",
                   help="run the plant and the firmware on CPU N only. They take turns "
                        "(the plant answers FW_SYNC while the firmware sleeps), and a stall "
                        "of that CPU then stops both together instead of one")
    p.add_argument("--spin-us", type=count(0, 1_000_000), default=0, metavar="US",
                   help="real time: the firmware wakes US microseconds before each tick and "
                        "busy-waits the rest (costs US per period of a core; default 0)")
    p.add_argument("--no-bus-log", action="store_true",
                   help="do not record the bus (the recorder is one more process on the CPUs)")
    p.add_argument("--log-formats", type=log_formats, default=(".log", ".asc", ".blf", ".mf4"),
                   metavar="LIST", help="bus logs to write, of log,asc,blf,mf4 (default all; "
                                        "the .log is always written, and mf4 costs about "
                                        "50 us a frame)")
    p.add_argument("--xcp-secret-file", metavar="FILE",
                   help="give the firmware this XCP secret (32 hex digits), so that "
                        "`python -m host_sim xcp --secret-file FILE` can calibrate and record "
                        "DAQ while the run goes on")
    p.add_argument("--xcp-max-load", type=number(0.0, 100.0), metavar="PCT",
                   help="the bus load XCP DAQ may bring the total to (the firmware's default "
                        "90 %%; the paper plant's control traffic alone takes 77 %% of 1 Mbit/s "
                        "at 1 kHz, worst case)")
    p.add_argument("--out", default="out/hil", help="output folder (default out/hil)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def _line(mode: str, s: dict[str, Any]) -> str:
    """The run's one-line figures."""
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
    return line


def _left_line(left: dict[str, Any]) -> str:
    """The line that says where the plant left its operating region."""
    lo, hi = left["region"]
    return (f"  PLANT LEFT ITS REGION: {left['state']} ({left['name']}) = {left['value']:.4g} "
            f"outside [{lo:g}, {hi:g}] by more than {100 * left['margin']:g} % of its width "
            f"at t = {left['t_s']:.3f} s (period {left['step']}); "
            f"{left['periods_outside']} periods that far out in all")


def run(a: argparse.Namespace) -> int:
    """Each case in each mode; exit 2 when the bus already carries the protocol's frames
    (before anything starts), 4 when a run that should be the SIL run is not, 5 when the
    plant left its operating region (a plant file's; built-in models have none), 6 when the
    firmware saw samples from two producers (its summary's source_faults); the first of
    6, 4, 5 that a run shows."""
    import numpy as np

    from host_sim.bus.bus_check import LISTEN_S, check_bus_free, two_producers_line
    from host_sim.bus.channel import Bus, open_bus, where_measured
    from host_sim.bus.hil import run_hil
    from host_sim.bus.hil_result import summary
    from host_sim.sil import params, scenario
    from host_sim.sil.native import SilController
    from host_sim.sil.runner import run_case
    sc = scenario.load(a.scenario)
    base = params.load(a.params) if a.params else sc.params()
    if a.params:
        sc.check_run(base)  # the run's length and reference at the other file's Ts
    cases = [sc.case(n) for n in a.case] if a.case else [sc.case("adapt_sw")]
    modes = a.mode or ["lockstep", "realtime"]
    bus = Bus(channel=a.channel, interface=a.interface, bitrate=a.bitrate)
    open_bus(bus.channel, bus.interface, bus.bitrate).shutdown()  # fails here without a bus
    check_bus_free(bus)  # before anything is made: a busy bus is refused (BusBusy, exit 2)
    out = output_dir(a.out)
    checked = True  # the first run's check was this one; run_hil checks before each other
    firmware_args = ((["--xcp-secret-file", a.xcp_secret_file] if a.xcp_secret_file else [])
                     + (["--xcp-max-load", f"{a.xcp_max_load:g}"] if a.xcp_max_load else []))
    status = 0
    print(f"measured on: {where_measured()}")
    for case in cases:
        for mode in modes:
            print(f"hil {mode} {case.name}: {case.title} on {a.channel}", file=sys.stderr)
            r = run_hil(sc, case, bus, mode, out, params=base, steps=a.steps,
                        progress=not a.quiet, rate_hz=a.rate, record=not a.no_bus_log,
                        plant_rt=not a.plant_no_rt, log_formats=a.log_formats,
                        firmware_args=firmware_args, cpu=a.cpu, spin_us=a.spin_us,
                        bus_check_s=0.0 if checked else LISTEN_S)
            checked = False
            if r.interrupted:
                return report_interruption(f"{case.name} ({mode})", len(r.t), r.steps_planned,
                                           r.interrupted, [out / f"{r.stem}.csv",
                                                           out / f"{r.stem}.json"])
            s = summary(r)
            print(_line(mode, s))
            two = two_producers_line(r.firmware)
            if two is not None:  # before the SIL comparison: the cause of its difference
                print(two)
                status = status or 6
            if s["left_region"]:
                print(_left_line(s["left_region"]))
                status = status or 5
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
