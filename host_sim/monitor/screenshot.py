"""A picture of the live page: headless Chromium driven through its DevTools protocol
(tornado's websocket client), waiting until the page has drawn data.

`chromium --headless --screenshot` alone takes the picture right after the page's load, before
bokeh has built the document and streamed the first data into it: a blank page. Here the page
is asked, with Runtime.evaluate, how many points the bokeh document's data sources hold in a
named column; once they hold some and the document is idle (every view rendered) and two
animation frames have passed, Page.captureScreenshot takes the picture.
"""
from __future__ import annotations

import asyncio
import base64
import json
import os
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

from host_sim.support.atomic import atomic_open

SIZE = (1400, 1100)


class ScreenshotError(RuntimeError):
    """The picture could not be taken: no browser, its DevTools did not answer, or the page
    did not draw its data in time (the message says which)."""


def chromium() -> str | None:
    """The browser binary, if installed (tools/setup.sh installs Debian's chromium)."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def time_scale() -> float:
    """HOST_SIM_TIME_SCALE (tools/vm sets 100 for the emulated kernel), the factor on the
    wait for the page; 1 when unset or not a number of at least 1."""
    try:
        return max(1.0, float(os.environ.get("HOST_SIM_TIME_SCALE", "") or 1.0))
    except ValueError:
        return 1.0


def points_js(column: str) -> str:
    """A JavaScript expression: the most points any ColumnDataSource of the page's bokeh
    document holds in column, or -1 while there is no document, or it is not idle yet."""
    name = json.dumps(column)
    return f"""(() => {{
  const docs = (window.Bokeh && window.Bokeh.documents) || [];
  if (docs.length === 0 || !docs[0].is_idle) return -1;
  let most = 0;
  for (const m of docs[0].all_models) {{
    if (!m || m.data === undefined || m.data === null) continue;
    const col = m.data instanceof Map ? m.data.get({name}) : m.data[{name}];
    if (col !== undefined && col !== null && col.length > most) most = col.length;
  }}
  return most;
}})()"""


FRAMES_JS = ("new Promise(r => requestAnimationFrame(() => requestAnimationFrame("
             "() => r(true))))")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])



def _die_with_parent() -> None:
    """In the browser's process before it starts: SIGKILL when the thread that started it
    ends (PR_SET_PDEATHSIG), so that a monitor ended by a signal, whose screenshot thread
    dies without its clean-up, leaves no browser behind."""
    import ctypes
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, 9, 0, 0, 0)  # PR_SET_PDEATHSIG, SIGKILL
    except (OSError, AttributeError):
        pass

async def _devtools(port: int, deadline: float) -> str:
    """The page target's websocket address, once Chromium's DevTools answer."""
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2) as r:
                tabs = json.load(r)
            return str(next(t for t in tabs if t["type"] == "page")["webSocketDebuggerUrl"])
        except (OSError, StopIteration, ValueError, KeyError):
            await asyncio.sleep(0.1)
    raise ScreenshotError("chromium's DevTools did not answer in time")


async def _shot(url: str, column: str | None, timeout_s: float,
                size: tuple[int, int]) -> tuple[bytes, int]:
    """The PNG of url once column has points (None: once the document is idle), and how
    many points it had."""
    from tornado.websocket import websocket_connect
    port = _free_port()
    with tempfile.TemporaryDirectory() as profile:
        # The browser opens no CAN socket: the stand-in's LD_PRELOAD (tools/canshim) is not
        # passed on to it and its helper processes.
        env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
        proc = subprocess.Popen([chromium() or "chromium", "--headless=new", "--no-sandbox",
                                 "--disable-gpu", f"--remote-debugging-port={port}",
                                 f"--user-data-dir={profile}",
                                 f"--window-size={size[0]},{size[1]}", "about:blank"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                                preexec_fn=_die_with_parent)
        try:
            deadline = time.monotonic() + timeout_s
            ws = await websocket_connect(await _devtools(port, deadline),
                                         max_message_size=1 << 28)
            n = 0

            async def call(method: str, **params: Any) -> dict[str, Any]:
                nonlocal n
                n += 1
                await ws.write_message(json.dumps({"id": n, "method": method,
                                                   "params": params}))
                while True:
                    raw = await ws.read_message()
                    if raw is None:
                        raise ScreenshotError("chromium closed its DevTools connection")
                    msg = json.loads(raw)
                    if msg.get("id") == n:
                        if "error" in msg:
                            raise ScreenshotError(f"chromium: {method}: {msg['error']}")
                        return dict(msg.get("result", {}))

            async def value(expr: str, promise: bool = False) -> Any:
                r = await call("Runtime.evaluate", expression=expr, returnByValue=True,
                               awaitPromise=promise)
                return r.get("result", {}).get("value")
            await call("Page.enable")
            await call("Page.navigate", url=url)
            probe = points_js(column or "__none__")
            points = -1
            while time.monotonic() < deadline:
                got = await value(probe)
                points = int(got) if isinstance(got, (int, float)) else -1
                if points > 0 or (column is None and points == 0):
                    break
                await asyncio.sleep(0.1)
            else:
                raise ScreenshotError(
                    f"the page at {url} did not draw its data in {timeout_s:g} s ("
                    + ("no bokeh document" if points < 0 else f"no points of {column}") + ")")
            await value(FRAMES_JS, promise=True)  # the canvas painted with them
            r = await call("Page.captureScreenshot", format="png")
            return base64.b64decode(r["data"]), points
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def capture(url: str, out: Path, column: str | None = "S", timeout_s: float = 30.0,
            size: tuple[int, int] = SIZE) -> int:
    """Open url in headless Chromium, wait until the bokeh document's data sources hold
    points in column (None: until the document is idle), and write the PNG to out
    atomically; returns the points drawn. ScreenshotError says what went wrong (one retry
    when the browser's DevTools connection fails)."""
    if chromium() is None:
        raise ScreenshotError("chromium is not installed: run tools/setup.sh (it installs "
                              "Debian's chromium)")
    try:
        png, points = asyncio.run(_shot(url, column, timeout_s, size))
    except (OSError, TypeError):  # the DevTools websocket refused or dropped: once more
        png, points = asyncio.run(_shot(url, column, timeout_s, size))
    with atomic_open(out, "wb") as f:
        f.write(png)
    return points
