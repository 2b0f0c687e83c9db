"""`python -m host_sim monitor`: the live view of the running controller in the browser."""
from __future__ import annotations

import threading
from pathlib import Path
from typing import Any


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
    p.set_defaults(func=run)


def run(a: Any) -> int:
    """Run the monitor until interrupted."""
    import sys

    from host_sim.bus.channel import open_bus
    from host_sim.monitor.page import serve
    from host_sim.monitor.telemetry import (
        Telemetry,
        limits_from_params,
        poll_limits,
        read_bus,
        read_log,
    )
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
        bus = open_bus(a.channel, a.interface)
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
