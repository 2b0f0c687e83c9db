"""Keep python-can from importing asammdf until an .mf4 file is written or read.

python-can's `can.io.mf4` imports asammdf (and with it pandas and sympy) whenever `can` is
imported: 0.6 s on this machine and about a minute in the emulated kernel, paid by every
process that touches the bus, for a format most of them never use. A finder on sys.meta_path
makes that one import fail (python-can then sets its `asammdf` to None, as when asammdf is not
installed); any other importer gets asammdf as usual. mf4() turns the deferral off and
reloads `can.io.mf4`, whose module dict python-can's writer and reader classes use, so that
can.MF4Writer, can.LogReader("x.mf4") and the rest work from then on.
"""
from __future__ import annotations

import importlib
import sys
from types import FrameType, ModuleType
from typing import Any


class _Defer:
    """Refuses `import asammdf` while can/io/mf4.py is the one importing it."""

    active = True

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> None:
        if self.active and name == "asammdf":
            frame: FrameType | None = sys._getframe(1)
            while frame is not None:
                if frame.f_code.co_filename.replace("\\", "/").endswith("can/io/mf4.py"):
                    raise ImportError("asammdf deferred by host_sim.support.deferred_mf4 "
                                      "(mf4() loads it)")
                frame = frame.f_back
        return None


_DEFER = _Defer()


def install() -> None:
    """Defer python-can's asammdf import (no effect once `can` has been imported)."""
    if "can" not in sys.modules and _DEFER not in sys.meta_path:
        sys.meta_path.insert(0, _DEFER)


def mf4() -> ModuleType:
    """python-can's MF4 module with asammdf loaded (ImportError if asammdf is missing)."""
    _DEFER.active = False
    import can.io.mf4 as m
    if getattr(m, "asammdf", None) is None:
        m = importlib.reload(m)
        if m.asammdf is None:
            raise ImportError("the .mf4 format needs asammdf (pip install asammdf)")
    return m
