"""Live view of the running controller in the browser: S and +-S_LIM, u and +-u_max, the
estimates and the fault state, from the firmware's telemetry on the bus or from a recorded
log (.log, .asc, .blf, .mf4). A bokeh server on 127.0.0.1; `python -m host_sim monitor`.

Telemetry groups are placed on the firmware's clock by their FW_TLM_TIME (real time: the
firmware's clock; lockstep: the controller's); FW_ACTUATOR frames, which carry no time, are
placed by their arrival, shifted onto that clock by the last group's arrival. S_LIM and
u_max come from --params, or are read over XCP from the running firmware (no key needed to
read), again every 2 s so that a calibration shows.
"""
from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from . import canbus

ROLLOVER = 50_000  # points kept per line on the page
STATES = {0: "running", 1: "waiting", 2: "stale"}
COLORS = {"S": "#1f77b4", "S_Delta": "#ff7f0e", "lim": "#d62728", "u": "#2ca02c",
          "u_c": "#9467bd", "u_sw": "#8c564b", "theta_f": "#1f77b4", "theta_g": "#e377c2",
          "state": "#7f7f7f"}


@dataclass
class Telemetry:
    """What the decoder has seen, taken by the page in pieces (thread-safe)."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    t: list[float] = field(default_factory=list)        # group times, s
    s: list[float] = field(default_factory=list)
    s_delta: list[float] = field(default_factory=list)
    u_c: list[float] = field(default_factory=list)
    u_sw: list[float] = field(default_factory=list)
    state: list[float] = field(default_factory=list)
    t_u: list[float] = field(default_factory=list)      # FW_ACTUATOR times, s
    u: list[float] = field(default_factory=list)
    theta: dict[tuple[int, int], float] = field(default_factory=dict)  # (net, index) -> value
    frames: int = 0
    stale_faults: int = 0
    s_lim: float = math.nan
    u_max: float = math.nan
    limits_from: str = ""
    # decoder state
    _group: dict[str, float] = field(default_factory=dict)
    _epoch: int = 0
    _last_us: int | None = None
    _t0_us: int | None = None
    _offset: float | None = None    # group time - arrival time of the last group

    def feed(self, msg: can.Message) -> None:
        """One frame (from the bus or a log)."""
        fid = msg.arbitration_id
        with self.lock:
            self.frames += 1
            if fid == 0x180:
                act = canbus.decode_actuator(msg)
                if act is not None and self._offset is not None:
                    self.t_u.append(msg.timestamp + self._offset)
                    self.u.append(act.u)
                return
            tlm = canbus.decode_telemetry(msg)
            if tlm is None:
                return
            name, v = tlm
            if name == "FW_TLM_METRIC":
                self._group.update(S=v["S"], SDelta=v["SDelta"])
            elif name == "FW_TLM_CONTROL":
                self._group.update(Uc=v["Uc"], Usw=v["Usw"])
            elif name == "FW_TLM_THETA":
                self.theta[(int(v["Net"]), int(v["Index"]))] = float(v["Value"])
            elif name == "FW_TLM_HEALTH":
                self._group["FaultState"] = v["FaultState"]
            elif name == "FW_TLM_COUNTERS":
                self.stale_faults = int(v.get("StaleFaults", self.stale_faults))
            elif name == "FW_TLM_TIME":
                t = self._time(int(v["TimeUs"]))
                g, self._group = self._group, {}
                self._offset = t - msg.timestamp
                self.t.append(t)
                self.s.append(g.get("S", math.nan))
                self.s_delta.append(g.get("SDelta", math.nan))
                self.u_c.append(g.get("Uc", math.nan))
                self.u_sw.append(g.get("Usw", math.nan))
                self.state.append(g.get("FaultState", math.nan))

    def _time(self, us: int) -> float:
        """TimeUs unwrapped past 2^32, in s from the first group."""
        if self._last_us is not None and us < self._last_us - (1 << 31):
            self._epoch += 1 << 32
        self._last_us = us
        full = self._epoch + us
        if self._t0_us is None:
            self._t0_us = full
        return (full - self._t0_us) * 1e-6

    def take(self, since: dict[str, int]) -> dict[str, Any]:
        """What is new since the counts in since (updated), and the latest estimates."""
        with self.lock:
            n, m = since.get("g", 0), since.get("u", 0)
            out = {"g": dict(t=self.t[n:], S=self.s[n:], S_Delta=self.s_delta[n:],
                             u_c=self.u_c[n:], u_sw=self.u_sw[n:], state=self.state[n:]),
                   "u": dict(t=self.t_u[m:], u=self.u[m:]),
                   "theta": dict(self.theta), "frames": self.frames,
                   "stale_faults": self.stale_faults, "s_lim": self.s_lim,
                   "u_max": self.u_max, "limits_from": self.limits_from}
            since["g"], since["u"] = len(self.t), len(self.t_u)
            return out


def read_log(tel: Telemetry, path: Path, speed: float, stop: threading.Event) -> None:
    """Feed a recorded log: all at once (speed 0) or at speed times its own pace."""
    start_wall, start_log = time.monotonic(), None
    if path.suffix.lower() == ".mf4":
        from ._defer import mf4
        mf4()  # python-can's MF4 reader, with asammdf
    for msg in can.LogReader(str(path)):
        if stop.is_set():
            return
        if speed > 0:
            start_log = msg.timestamp if start_log is None else start_log
            wait = (msg.timestamp - start_log) / speed - (time.monotonic() - start_wall)
            if wait > 0:
                time.sleep(wait)
        tel.feed(msg)


def read_bus(tel: Telemetry, bus: can.BusABC, stop: threading.Event) -> None:
    """Feed live frames until stop."""
    while not stop.is_set():
        msg = bus.recv(timeout=0.2)
        if msg is not None:
            tel.feed(msg)


def poll_limits(tel: Telemetry, channel: str, interface: str, stop: threading.Event) -> None:
    """S_LIM and u_max over XCP from the running firmware, every 2 s (silently nothing
    when it does not answer: the page then says the limits are unknown)."""
    from . import xcp
    while not stop.is_set():
        try:
            with xcp.Session(channel, interface=interface, timeout=2.0) as s:
                while not stop.is_set():
                    s_lim, u_max = float(s.read("s_lim")), float(s.read("u_max"))
                    with tel.lock:
                        tel.s_lim, tel.u_max, tel.limits_from = s_lim, u_max, "XCP"
                    stop.wait(2.0)
        except Exception:  # noqa: BLE001 - no firmware (yet), no XCP: try again later
            stop.wait(2.0)


def limits_from_params(tel: Telemetry, path: Path) -> None:
    """S_LIM and u_max of a PARAMS.json."""
    from . import params as params_mod
    p = params_mod.load(path)
    tel.s_lim, tel.u_max = float(p["s_lim"]), float(p["actuator"]["u_max"])
    tel.limits_from = path.name


def make_document(tel: Telemetry, window_s: float, follow: bool) -> Any:
    """The page: a bokeh document factory (one per browser tab)."""
    from bokeh.layouts import column, row
    from bokeh.models import ColumnDataSource, FixedTicker, Range1d
    from bokeh.models.annotations import Legend
    from bokeh.models.widgets import Div
    from bokeh.plotting import figure

    def build(doc: Any) -> None:
        since: dict[str, int] = {}
        g = ColumnDataSource(dict(t=[], S=[], S_Delta=[], u_c=[], u_sw=[], state=[]))
        u = ColumnDataSource(dict(t=[], u=[]))
        lim = ColumnDataSource(dict(t=[0.0, 1.0], s_hi=[math.nan] * 2, s_lo=[math.nan] * 2,
                                    u_hi=[math.nan] * 2, u_lo=[math.nan] * 2))
        th = ColumnDataSource(dict(i_f=[], v_f=[]))
        tg = ColumnDataSource(dict(i_g=[], v_g=[]))
        kw: dict[str, Any] = dict(frame_width=780, height=230,  # time axes aligned
                                  tools="pan,wheel_zoom,box_zoom,reset,save")
        fs = figure(title="tracking error metric S (paper plant: m/s)", x_axis_label="t [s], "
                    "the firmware's clock", y_axis_label="S [m/s]", **kw)
        def limits(fig: Any, hi: str, lo: str) -> list[Any]:
            """The dashed +- limit pair, one legend entry."""
            return [fig.line("t", y, source=lim, color=COLORS["lim"], line_dash="dashed",
                             line_width=2) for y in (hi, lo)]
        items: list[Any] = [("S", [fs.line("t", "S", source=g, color=COLORS["S"], line_width=2)]),
                 ("S_Delta", [fs.line("t", "S_Delta", source=g, color=COLORS["S_Delta"])]),
                 ("+-S_LIM", limits(fs, "s_hi", "s_lo"))]
        fs.add_layout(Legend(items=items), "right")
        fu = figure(title="command u (paper plant: N)", x_range=fs.x_range,
                    x_axis_label="t [s], the firmware's clock", y_axis_label="u [N]", **kw)
        items = [("u applied (FW_ACTUATOR)", [fu.line("t", "u", source=u, color=COLORS["u"],
                                                      line_width=2)]),
                 ("u_c", [fu.line("t", "u_c", source=g, color=COLORS["u_c"])]),
                 ("u_sw", [fu.line("t", "u_sw", source=g, color=COLORS["u_sw"])]),
                 ("+-u_max", limits(fu, "u_hi", "u_lo"))]
        fu.add_layout(Legend(items=items), "right")
        fst = figure(title="fault state", x_range=fs.x_range, height=160, frame_width=780,
                     x_axis_label="t [s], the firmware's clock",
                     y_range=Range1d(start=-0.3, end=2.3),
                     tools="pan,wheel_zoom,reset")
        fst.step("t", "state", source=g, color=COLORS["state"], line_width=2, mode="after")
        fst.yaxis.ticker = FixedTicker(ticks=[0, 1, 2])
        fst.yaxis.major_label_overrides = {float(k): v for k, v in STATES.items()}
        fth = figure(title="estimates (latest, from FW_TLM_THETA)", width=560, height=300,
                     x_axis_label="index (H weights, then the bias)", y_axis_label="value",
                     tools="reset,save")
        items = [("theta_f", [fth.scatter("i_f", "v_f", source=th, color=COLORS["theta_f"],
                                          size=8)]),
                 ("theta_g", [fth.scatter("i_g", "v_g", source=tg, color=COLORS["theta_g"],
                                          size=8, marker="square")])]
        fth.add_layout(Legend(items=items), "right")
        info = Div(text="waiting for telemetry ...", width=460)
        if follow:
            xr: Any = fs.x_range  # a DataRange1d
            xr.follow, xr.follow_interval, xr.range_padding = "end", window_s, 0.0

        def refresh() -> None:
            d = tel.take(since)
            if d["g"]["t"]:
                g.stream(d["g"], rollover=ROLLOVER)
            if d["u"]["t"]:
                u.stream(d["u"], rollover=ROLLOVER)
            ts = list(g.data["t"]) + list(u.data["t"])
            if ts:
                a, b = min(ts), max(ts)
                lim.data = dict(t=[a, b], s_hi=[d["s_lim"]] * 2, s_lo=[-d["s_lim"]] * 2,
                                u_hi=[d["u_max"]] * 2, u_lo=[-d["u_max"]] * 2)
            tf = sorted((i, v) for (net, i), v in d["theta"].items() if net == 0)
            tgl = sorted((i, v) for (net, i), v in d["theta"].items() if net == 1)
            th.data = dict(i_f=[i for i, _ in tf], v_f=[v for _, v in tf])
            tg.data = dict(i_g=[i for i, _ in tgl], v_g=[v for _, v in tgl])
            n = len(g.data["t"])
            state = STATES.get(int(g.data["state"][-1]), "?") if n and not math.isnan(
                g.data["state"][-1]) else "unknown"
            limits = (f"S_LIM {d['s_lim']:g}, u_max {d['u_max']:g} (from {d['limits_from']})"
                      if d["limits_from"] else "S_LIM and u_max unknown (give --params, or "
                      "the firmware's XCP did not answer)")
            info.text = (f"<b>{d['frames']}</b> frames, {n} telemetry groups"
                         + (f", last at t = {g.data['t'][-1]:.3f} s" if n else "")
                         + f"<br>fault state: <b>{state}</b>, stale faults "
                         f"{d['stale_faults']}<br>{limits}")

        refresh()
        doc.add_periodic_callback(refresh, 250)
        doc.title = "rbfctl monitor"
        doc.add_root(column(fs, fu, fst, row(fth, info)))
    return build


def serve(sources: Iterable[Any], tel: Telemetry, port: int, window_s: float, follow: bool,
          stop: threading.Event, ready: Any = None) -> None:
    """Run the bokeh server on 127.0.0.1:port until interrupted (the sources are threads
    already started)."""
    os.environ.setdefault("BOKEH_RESOURCES", "server")  # BokehJS from this server, no CDN
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server
    app = Application(FunctionHandler(make_document(tel, window_s, follow)))
    server = Server({"/": app}, port=port, address="127.0.0.1",
                    allow_websocket_origin=[f"127.0.0.1:{port}", f"localhost:{port}"])
    server.start()
    if ready is not None:
        ready(f"http://127.0.0.1:{server.port}/")
    try:
        server.io_loop.start()
    finally:
        stop.set()
        server.stop()
        for t in sources:
            t.join(timeout=2.0)


def add_parser(sub: Any) -> None:
    """The monitor command."""
    p = sub.add_parser("monitor", help="live view in the browser: S, u, estimates, fault state",
                       description="Serve a live page (bokeh, on 127.0.0.1) with S and "
                                   "+-S_LIM, the command and +-u_max, the estimates and the "
                                   "fault state, from the firmware's telemetry on a CAN "
                                   "channel while a HIL run goes on, or from a recorded log. "
                                   "Open the printed address in a browser; Ctrl-C stops.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("-c", "--channel", default="vcan0", help="CAN channel (vcan0)")
    src.add_argument("--log", type=Path, help="a recorded log instead: .log, .asc, .blf, .mf4")
    p.add_argument("-i", "--interface", default="socketcan", help="python-can interface")
    p.add_argument("--params", type=Path, help="PARAMS.json for S_LIM and u_max (default: "
                                                "read them from the firmware over XCP)")
    p.add_argument("--port", type=int, default=5006, help="HTTP port (5006; 0: any free)")
    p.add_argument("--window", type=float, default=10.0, metavar="S",
                   help="seconds shown while live (10)")
    p.add_argument("--speed", type=float, default=0.0,
                   help="replay a log at this many times its pace (0: all at once)")
    p.set_defaults(func=cmd)


def cmd(a: Any) -> int:
    """Run the monitor until interrupted."""
    import sys
    tel = Telemetry()
    stop = threading.Event()
    if a.params is not None:
        limits_from_params(tel, a.params)
    threads: list[threading.Thread] = []
    if a.log is not None:
        if not a.log.exists():
            raise FileNotFoundError(f"{a.log}: no such log")
        threads.append(threading.Thread(target=read_log, args=(tel, a.log, a.speed, stop),
                                        daemon=True))
        follow = a.speed > 0
    else:
        bus = canbus.open_bus(a.channel, a.interface)
        threads.append(threading.Thread(target=read_bus, args=(tel, bus, stop), daemon=True))
        if a.params is None:
            threads.append(threading.Thread(target=poll_limits, daemon=True,
                                            args=(tel, a.channel, a.interface, stop)))
        follow = True
    for t in threads:
        t.start()

    def ready(url: str) -> None:
        print(f"monitor: {url} ({a.log or a.channel}); Ctrl-C stops", file=sys.stderr,
              flush=True)
    serve(threads, tel, a.port, a.window, follow, stop, ready)
    return 0
