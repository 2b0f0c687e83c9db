"""A headless Chromium screenshot through the DevTools protocol (tornado's websocket
client): `--screenshot` alone takes the picture before a bokeh page has drawn."""
from __future__ import annotations

import asyncio
import base64
import json
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path


def chromium() -> str | None:
    """The browser binary, if installed (tools/setup.sh installs Debian's chromium)."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


async def _shot(url: str, out: Path, wait_s: float, size: tuple[int, int]) -> None:
    from tornado.websocket import websocket_connect
    port = _free_port()
    with tempfile.TemporaryDirectory() as profile:
        proc = subprocess.Popen([chromium() or "chromium", "--headless=new", "--no-sandbox",
                                 "--disable-gpu", f"--remote-debugging-port={port}",
                                 f"--user-data-dir={profile}",
                                 f"--window-size={size[0]},{size[1]}", "about:blank"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            page = None
            deadline = time.monotonic() + 30
            while page is None and time.monotonic() < deadline:
                try:
                    tabs = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json"))
                    page = next(t for t in tabs if t["type"] == "page")
                except (OSError, StopIteration, ValueError):
                    await asyncio.sleep(0.1)
            if page is None:
                raise RuntimeError("chromium's DevTools did not come up")
            ws = await websocket_connect(page["webSocketDebuggerUrl"], max_message_size=1 << 28)
            n = 0

            async def call(method: str, **params: object) -> dict:
                nonlocal n
                n += 1
                ws.write_message(json.dumps({"id": n, "method": method, "params": params}))
                while True:
                    msg = json.loads(await ws.read_message())
                    if msg.get("id") == n:
                        return msg.get("result", {})
            await call("Page.enable")
            await call("Page.navigate", url=url)
            await asyncio.sleep(wait_s)
            r = await call("Page.captureScreenshot", format="png")
            out.write_bytes(base64.b64decode(r["data"]))
        finally:
            proc.terminate()
            proc.wait(timeout=10)


def screenshot(url: str, out: Path, wait_s: float = 4.0,
               size: tuple[int, int] = (1400, 1100)) -> Path:
    """Open url in headless Chromium, wait, and save a PNG (a second try if the browser's
    DevTools connection fails the first time)."""
    try:
        asyncio.run(_shot(url, out, wait_s, size))
    except (OSError, RuntimeError, TypeError):
        asyncio.run(_shot(url, out, wait_s, size))
    return out


def count_color(png: Path, rgb: tuple[int, int, int], tol: int = 24) -> int:
    """Pixels within tol of a colour."""
    import numpy as np
    from PIL import Image
    px = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    return int(np.all(np.abs(px - np.array(rgb)) <= tol, axis=2).sum())


if __name__ == "__main__":  # python browser.py URL OUT.png (for tests that run in a shell)
    import sys
    screenshot(sys.argv[1], Path(sys.argv[2]), wait_s=3.0)
