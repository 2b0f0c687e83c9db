"""`python -m host_sim monitor`: the live view of the running controller in the browser, or
a picture of it (--screenshot)."""
from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from host_sim.cli.common import number


def add_parser(sub: Any) -> None:
    """The monitor command."""
    p = sub.add_parser("monitor", help="live view in the browser: S, u, estimates, fault state",
                       description="Serve a live page (bokeh, on 127.0.0.1) with S and "
                                   "+-S_LIM, the command and +-u_max, the estimates and the "
                                   "fault state, from the firmware's telemetry on a CAN "
                                   "channel while a HIL run goes on, or from a recorded log. "
                                   "Open the printed address in a browser; Ctrl-C stops. "
                                   "With --screenshot, write a PNG of the page once it has "
                                   "drawn the telemetry gathered in --after seconds, and exit.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("-c", "--channel", default="vcan0", help="CAN channel (vcan0)")
    src.add_argument("--log", type=Path, help="a recorded log instead: .log, .asc, .blf, .mf4")
    p.add_argument("-i", "--interface", default="socketcan", help="python-can interface")
    p.add_argument("--params", type=Path, help="PARAMS.json for S_LIM and u_max (default: "
                                                "read them from the firmware over XCP)")
    p.add_argument("--port", type=int, default=None,
                   help="HTTP port (5006; with --screenshot any free one; 0: any free)")
    p.add_argument("--window", type=float, default=10.0, metavar="S",
                   help="seconds shown while live (10)")
    p.add_argument("--speed", type=float, default=0.0,
                   help="replay a log at this many times its pace (0: all at once)")
    p.add_argument("--screenshot", type=Path, metavar="FILE",
                   help="write a PNG of the page (headless Chromium) and exit: 0 when "
                        "written, 2 when no telemetry came or the page did not draw it")
    p.add_argument("--after", type=number(0.0, 3600.0), default=5.0, metavar="S",
                   help="with --screenshot: seconds of telemetry gathered first (5; a log "
                        "read all at once needs none)")
    p.set_defaults(func=run)


def run(a: Any) -> int:
    """Run the monitor until interrupted, or until the screenshot is written."""
    import sys

    from host_sim.monitor.page import serve
    from host_sim.monitor.telemetry import (
        Telemetry,
        check_log,
        limits_from_params,
        load_log,
        poll_limits,
        read_bus,
        read_log,
    )
    shot = a.screenshot
    if shot is not None:
        from host_sim.monitor.screenshot import chromium
        if chromium() is None:
            raise ValueError("--screenshot needs chromium, which is not installed: run "
                             "tools/setup.sh")
        if shot.is_dir() or not shot.parent.is_dir():
            raise ValueError(f"{shot}: name a file in an existing folder for the screenshot")
    tel = Telemetry()
    stop = threading.Event()
    if a.params is not None:
        limits_from_params(tel, a.params)
    threads: list[threading.Thread] = []
    source = str(a.log) if a.log is not None else a.channel
    if a.log is not None:
        if a.speed > 0:
            check_log(a.log)
            threads.append(threading.Thread(target=read_log, daemon=True,
                                            args=(tel, a.log, a.speed, stop)))
        else:
            load_log(tel, a.log)
            if shot is not None and not tel.t:
                raise ValueError(f"{a.log}: holds no telemetry of the firmware (FW_TLM_TIME), "
                                 "nothing to draw")
        follow = a.speed > 0
    else:
        from host_sim.bus.channel import open_bus
        bus = open_bus(a.channel, a.interface)
        threads.append(threading.Thread(target=read_bus, args=(tel, bus, stop), daemon=True))
        if a.params is None:
            threads.append(threading.Thread(target=poll_limits, daemon=True,
                                            args=(tel, a.channel, a.interface, stop)))
        follow = True
    for t in threads:
        t.start()

    def ready(url: str) -> None:
        print(f"monitor: {url} ({source}); " + ("taking the screenshot" if shot else
                                                "Ctrl-C stops"), file=sys.stderr, flush=True)

    def screenshot(url: str) -> None:
        """Gather, check that telemetry came, take the picture once the page drew it."""
        from host_sim.monitor.screenshot import ScreenshotError, capture, time_scale
        if threads or a.log is None:
            stop.wait(a.after)
        with tel.lock:
            groups = len(tel.t)
        if groups == 0:
            raise ValueError(
                f"no telemetry from the firmware in {a.after:g} s on {source}: is a HIL run "
                "going on there (python -m host_sim hil --mode realtime)?" if a.log is None
                else f"{source}: no telemetry of the firmware (FW_TLM_TIME) in its first "
                     f"{a.after:g} s at --speed {a.speed:g}: give a longer --after")
        try:
            points = capture(url, shot, column="S", timeout_s=30.0 * time_scale())
        except ScreenshotError as exc:
            raise ValueError(f"--screenshot: {exc}") from None
        print(f"monitor: screenshot {shot} ({groups} telemetry groups from {source}, "
              f"{points} drawn)", flush=True)
    port = a.port if a.port is not None else (0 if shot else 5006)
    serve(threads, tel, port, a.window, follow, stop, ready, screenshot if shot else None)
    return 0
