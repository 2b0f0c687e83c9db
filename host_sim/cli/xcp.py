"""`python -m host_sim xcp`: an XCP master for the running firmware (host_sim/xcp/master.py):
measure, calibrate, switch pages, record DAQ."""
from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path
from typing import Any

from host_sim.cli.common import can_id
from host_sim.xcp import a2l, daq, key, master


def seconds(text: str) -> float:
    """--timeout's type: a positive finite number of seconds."""
    try:
        return master.check_timeout(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a positive number of seconds "
                                         "(e.g. 2)") from None


TIMEOUT_HELP = ("seconds to wait for each answer of the firmware "
                f"({master.TIMEOUT_S:g}); no answer is an error that says so")


def add_parser(sub: Any) -> None:
    """The xcp command."""
    p = sub.add_parser("xcp", help="XCP master: measure, calibrate, DAQ on the running firmware",
                       description="Talk XCP on CAN (pyxcp over python-can) to the running "
                                   "firmware: read measurements, write calibration values "
                                   "(checked whole by the firmware, applied between two "
                                   "periods), switch pages, run a DAQ list on the control "
                                   "period's event. Objects are named as in the A2L.")
    p.add_argument("-c", "--channel", default="vcan0", help="CAN channel (vcan0)")
    p.add_argument("-i", "--interface", default="socketcan", help="python-can interface")
    p.add_argument("--elf", default=str(master.DEFAULT_ELF),
                   help="the firmware ELF whose DWARF gives the addresses "
                        "(build/host/firmware; build/target/rbfctl.elf for the MCU)")
    p.add_argument("--secret-file", help="the firmware's seed & key secret (32 hex digits); "
                                         "needed to calibrate and for DAQ")
    p.add_argument("--cmd-id", type=can_id, default=master.ID_CMD, help="master to slave (0x7F0)")
    p.add_argument("--res-id", type=can_id, default=master.ID_RES, help="slave to master (0x7F1)")
    p.add_argument("--timeout", type=seconds, default=master.TIMEOUT_S, metavar="S",
                   help=TIMEOUT_HELP)
    acts = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    acts.add_parser("list", help="the objects the ELF describes (no bus needed)")
    acts.add_parser("info", help="connect; the slave's identity, protection and DAQ limits")
    q = acts.add_parser("read", help="read measurements or calibration values")
    q.add_argument("names", nargs="+")
    q = acts.add_parser("write", help="write calibration values: NAME=VALUE ...")
    q.add_argument("assignments", nargs="+", metavar="NAME=VALUE")
    q = acts.add_parser("page", help="run the controller on page 0 (the configuration) or 1 "
                                     "(the working page)")
    q.add_argument("page", type=int, choices=(0, 1))
    q = acts.add_parser("ping", help="time the slave's answers: GET_STATUS round trips "
                                     "(p50, p99), no secret needed")
    q.add_argument("--count", type=int, default=1000, help="commands (1000)")
    q.add_argument("--json", help="write the round trips (us) as JSON")
    q = acts.add_parser("daq", help="record a DAQ list on the control period's event")
    q.add_argument("names", nargs="+")
    q.add_argument("--seconds", type=float, default=5.0, help="how long (5 s)")
    q.add_argument("--prescaler", type=int, default=1, help="every Nth period (1)")
    q.add_argument("--period-us", type=int, default=1000, help="the control period (1000 us)")
    q.add_argument("--timestamps", action="store_true",
                   help="the firmware's timestamp in each record (4 bytes of the first ODT)")
    q.add_argument("--csv", help="write the records to this CSV file")
    q.add_argument("--json", help="write the figures (records, lost, ODTs, bus load) as JSON")
    for action in acts.choices.values():  # also after the action: xcp read S --timeout 5
        action.add_argument("--timeout", type=seconds, default=argparse.SUPPRESS, metavar="S",
                            help=TIMEOUT_HELP)
    p.set_defaults(func=run)


def _secret(a: argparse.Namespace) -> bytes | None:
    return key.read_secret(a.secret_file) if a.secret_file else None


def _fmt(o: a2l.XcpObject, v: float | int | bytes) -> str:
    if isinstance(v, bytes):  # a string, the EPK: its text up to the NUL padding
        text = v.split(bytes(1), 1)[0].decode("ascii", "replace")
        return f'{o.name} = "{text}"'
    unit = f" {o.unit}" if o.unit else ""
    name = dict(o.values).get(int(v)) if o.values else None
    return f"{o.name} = {v:.7g}{unit}" + (f" ({name})" if name else "")


def run(a: argparse.Namespace) -> int:
    """The action asked for."""
    if a.action == "list":
        for o in a2l.objects(a.elf).values():
            kind = "cal " if o.calibration else "meas"
            print(f"{kind} {o.name:20s} 0x{o.address:04X} {o.a2l_type:12s} {o.unit:5s} {o.comment}")
        return 0
    if a.action == "ping":
        return _ping(a)
    secret = _secret(a)
    if a.action == "daq":
        return _daq(a, secret)
    pairs = _assignments(a) if a.action == "write" else []
    with master.Session(a.channel, a.elf, secret, a.interface, a.cmd_id, a.res_id,
                        a.timeout) as s:
        if a.action == "info":
            m = s.master
            print(f"connected to {s.call(m.identifier, 1)!r} on {a.channel}: MAX_CTO "
                  f"{m.slaveProperties.maxCto}, MAX_DTO {m.slaveProperties.maxDto}")
            st = s.call(m.getStatus)
            locked = [r for r in ("calpag", "daq") if getattr(st.resourceProtectionStatus, r)]
            print(f"locked: {', '.join(locked) or 'nothing'}; controller on page {s.page()}")
            for n in ("epk", "fault_state", "ticks", "controlled", "cal_applied",
                      "xcp_bad_keys"):
                print("  " + _fmt(s.obj(n), s.read(n)))
        elif a.action == "read":
            for n in a.names:
                print(_fmt(s.obj(n), s.read(n)))
        elif a.action == "write":
            s.unlock()
            for name, value in pairs:
                try:
                    s.write(name, value)
                except master.XcpError as e:
                    raise ValueError(f"{name} = {value:g} refused by the firmware ({e}): the "
                                     "whole parameter set must stay valid (see `firmware "
                                     "--check`); the controller runs on") from None
                print(f"{name} = {value:g}: accepted, in effect from the next period")
        elif a.action == "page":
            s.unlock()
            s.set_page(a.page)
            print(f"the controller runs on page {s.page()}")
    return 0


def _assignments(a: argparse.Namespace) -> list[tuple[str, float]]:
    """The NAME=VALUE pairs of `xcp write`, checked against the ELF's calibration objects
    before the bus is opened: a wrong name or value names the key and what it takes."""
    objects = a2l.objects(a.elf)
    pairs = []
    for item in a.assignments:
        name, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"{item!r}: expected NAME=VALUE, e.g. k_s=20")
        o = master.calibration(objects, name.strip())
        pairs.append((o.name, master.cal_value(o, value.strip())))
    return pairs


def _ping(a: argparse.Namespace) -> int:
    """GET_STATUS round trips (host_sim.xcp.latency), printed in the bench's form."""
    import json

    from host_sim.bus.channel import open_bus
    from host_sim.support.atomic import write_text_atomic
    from host_sim.xcp import latency
    if a.count < 1:
        raise ValueError(f"--count {a.count}: give at least 1")
    bus = open_bus(a.channel, a.interface)
    try:
        r = latency.round_trips(bus, a.count, a.cmd_id, a.res_id, a.timeout)
    except ValueError:  # CONNECT not answered (latency says less): the Session's one line
        raise master.XcpNoAnswer(master.no_answer("CONNECT", a.channel, a.cmd_id, a.res_id,
                                                  a.timeout)) from None
    finally:
        bus.shutdown()
    import os
    shim = os.environ.get("RBFCTL_TRANSPORT") == "canshim"
    print(r.line(f"{a.interface} {a.channel}" + (" over the CAN-socket stand-in" if shim else "")))
    if a.json:
        write_text_atomic(Path(a.json), json.dumps({"round_trip_us": r.us, "lost": r.lost,
                                                    "p50_us": r.percentile(0.5),
                                                    "p99_us": r.percentile(0.99)}))
    return 0


def _daq(a: argparse.Namespace, secret: bytes | None) -> int:
    if secret is None:
        raise ValueError("DAQ is locked until UNLOCK: give --secret-file")
    col = daq.run_daq(a.channel, a.names, a.seconds, secret, a.elf, a.period_us, a.prescaler,
                      a.timestamps, a.interface, a.cmd_id, a.res_id, a.timeout)
    print(f"daq: {len(col.rows)} records of {len(col.names)} signals in {col.odts()} ODTs, "
          f"{col.lost} records lost, {col.overload} packets the firmware could not queue, "
          f"bus load {col.bus_load:.1f} % (worst case)")
    if a.json:
        import json

        from host_sim.support.atomic import write_text_atomic
        write_text_atomic(Path(a.json), json.dumps({
            "signals": col.names, "records": len(col.rows), "records_lost": col.lost,
            "odts_per_record": col.odts(), "odts_lost": col.odts_lost(),
            "firmware_overload": col.overload, "bus_load_pct": col.bus_load,
            "seconds": a.seconds, "prescaler": a.prescaler, "period_us": a.period_us}) + "\n")
    if a.csv:
        from host_sim.support.atomic import write_text_atomic
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["t_us"] + col.names)
        for t, row in zip(col.t_us, col.rows):
            w.writerow([t] + row)
        write_text_atomic(Path(a.csv), buf.getvalue())
        print(f"wrote {a.csv}")
    elif col.rows:
        last = col.rows[-1]
        print("last: " + ", ".join(f"{n} = {v:.7g}" for n, v in zip(col.names, last)))
    return 0 if col.rows else 3

