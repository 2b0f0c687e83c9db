"""The live view's page: a bokeh server on 127.0.0.1 with S and +-S_LIM, u and [u_min, u_max], the
estimates and the fault state, from a Telemetry (host_sim.monitor.telemetry);
`python -m host_sim monitor`."""
from __future__ import annotations

import math
import os
import socket
import threading
from collections.abc import Callable, Iterable
from typing import Any

from host_sim.monitor.telemetry import ROLLOVER, STATES, Telemetry

COLORS = {"S": "#1f77b4", "S_Delta": "#ff7f0e", "lim": "#d62728", "u": "#2ca02c",
          "u_c": "#9467bd", "u_sw": "#8c564b", "theta_f": "#1f77b4", "theta_g": "#e377c2",
          "state": "#7f7f7f"}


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
        fs = figure(title=f"tracking error metric S [{tel.s_unit}]", x_axis_label="t [s], "
                    "the firmware's clock", y_axis_label=f"S [{tel.s_unit}]", **kw)
        def limits(fig: Any, hi: str, lo: str) -> list[Any]:
            """The dashed +- limit pair, one legend entry."""
            return [fig.line("t", y, source=lim, color=COLORS["lim"], line_dash="dashed",
                             line_width=2) for y in (hi, lo)]
        items: list[Any] = [("S", [fs.line("t", "S", source=g, color=COLORS["S"], line_width=2)]),
                 ("S_Delta", [fs.line("t", "S_Delta", source=g, color=COLORS["S_Delta"])]),
                 ("+-S_LIM", limits(fs, "s_hi", "s_lo"))]
        fs.add_layout(Legend(items=items), "right")
        fu = figure(title=f"command u: {tel.u_name} [{tel.u_unit}]", x_range=fs.x_range,
                    x_axis_label="t [s], the firmware's clock",
                    y_axis_label=f"u [{tel.u_unit}]", **kw)
        items = [("u applied (FW_ACTUATOR)", [fu.line("t", "u", source=u, color=COLORS["u"],
                                                      line_width=2)]),
                 ("u_c", [fu.line("t", "u_c", source=g, color=COLORS["u_c"])]),
                 ("u_sw", [fu.line("t", "u_sw", source=g, color=COLORS["u_sw"])]),
                 ("u_min, u_max", limits(fu, "u_hi", "u_lo"))]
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
                                u_hi=[d["u_max"]] * 2, u_lo=[d["u_min"]] * 2)
            tf = sorted((i, v) for (net, i), v in d["theta"].items() if net == 0)
            tgl = sorted((i, v) for (net, i), v in d["theta"].items() if net == 1)
            th.data = dict(i_f=[i for i, _ in tf], v_f=[v for _, v in tf])
            tg.data = dict(i_g=[i for i, _ in tgl], v_g=[v for _, v in tgl])
            n = len(g.data["t"])
            state = STATES.get(int(g.data["state"][-1]), "?") if n and not math.isnan(
                g.data["state"][-1]) else "unknown"
            limits = (f"S_LIM {d['s_lim']:g}, u in [{d['u_min']:g}, {d['u_max']:g}] (from "
                      f"{d['limits_from']})"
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
          stop: threading.Event, ready: Any = None,
          job: Callable[[str], None] | None = None) -> None:
    """Run the bokeh server on 127.0.0.1:port until interrupted (the sources are threads
    already started), or, given a job, until job(url) has run in a thread of its own; what
    the job raised is raised here."""
    os.environ.setdefault("BOKEH_RESOURCES", "server")  # BokehJS from this server, no CDN
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server
    app = Application(FunctionHandler(make_document(tel, window_s, follow)))
    if port == 0:  # the websocket's allowed origin names the port: choose it here
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = int(probe.getsockname()[1])
    server = Server({"/": app}, port=port, address="127.0.0.1",
                    allow_websocket_origin=[f"127.0.0.1:{port}", f"localhost:{port}"])
    server.start()
    url = f"http://127.0.0.1:{server.port}/"
    if ready is not None:
        ready(url)
    failed: list[BaseException] = []
    if job is not None:
        def run_job() -> None:
            try:
                job(url)
            except BaseException as exc:  # noqa: BLE001 - raised again in the server's thread
                failed.append(exc)
            finally:
                server.io_loop.add_callback(server.io_loop.stop)
        threading.Thread(target=run_job, name="monitor-job", daemon=True).start()
    try:
        server.io_loop.start()
    finally:
        stop.set()
        server.stop()
        for t in sources:
            t.join(timeout=2.0)
    if failed:
        raise failed[0]

