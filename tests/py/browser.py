"""The tests' headless-Chromium screenshot: host_sim.monitor.screenshot (DevTools protocol,
waiting until the bokeh page has drawn its data), and a pixel count of a colour in the PNG."""
from __future__ import annotations

from pathlib import Path

from host_sim.monitor.screenshot import capture, chromium

__all__ = ["chromium", "count_color", "screenshot"]


def screenshot(url: str, out: Path, column: str | None = "S", timeout_s: float = 60.0) -> Path:
    """Open url in headless Chromium, wait until the page's data sources hold points in
    column (None: until its document is idle), and save the PNG."""
    capture(url, out, column=column, timeout_s=timeout_s)
    return out


def count_color(png: Path, rgb: tuple[int, int, int], tol: int = 24) -> int:
    """Pixels within tol of a colour."""
    import numpy as np
    from PIL import Image
    px = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    return int(np.all(np.abs(px - np.array(rgb)) <= tol, axis=2).sum())


if __name__ == "__main__":  # python browser.py URL OUT.png (for tests that run in a shell)
    import sys
    screenshot(sys.argv[1], Path(sys.argv[2]))
