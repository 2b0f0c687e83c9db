"""Software-in-the-loop: the firmware control core (build/host/libctl_sil.so) stepped in-process.

The library is the firmware's own C code (firmware/*.c) plus a thin shim (tools/c/ctl_sil.c);
record columns come from the C side (tools/c/ctl_record.c), so Python never keeps a copy of
the layout. Deterministic: the same inputs give the same outputs bit for bit.
"""
from __future__ import annotations

import ctypes
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Self

import numpy as np

from host_sim.support.paths import SIL_LIBRARY

DEFAULT_LIB = SIL_LIBRARY
COUNTER_NAMES = ("steps", "rejected_nonfinite", "rejected_time", "numeric_faults", "clamps_f",
                 "clamps_g", "switching_steps", "mag_limited_steps", "slew_limited_steps",
                 "frozen_steps")

_LIB: ctypes.CDLL | None = None


def load_library(path: str | Path | None = None) -> ctypes.CDLL:
    """Load (once) the SIL shared library; raises FileNotFoundError with what to do."""
    global _LIB  # noqa: PLW0603 - one library per process
    if _LIB is not None and path is None:
        return _LIB
    lib_path = Path(path) if path else Path(os.environ.get("CTL_SIL_LIB", str(DEFAULT_LIB)))
    if not lib_path.exists():
        raise FileNotFoundError(f"{lib_path}: SIL library not built; run 'make' at the top of "
                                "the repository first")
    lib = ctypes.CDLL(str(lib_path))
    lib.sil_open.restype = ctypes.c_void_p
    lib.sil_open.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
    lib.sil_close.argtypes = [ctypes.c_void_p]
    lib.sil_order.argtypes = [ctypes.c_void_p]
    lib.sil_columns.argtypes = [ctypes.c_void_p]
    lib.sil_column_name.restype = ctypes.c_char_p
    lib.sil_column_name.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.sil_step.restype = ctypes.c_int
    lib.sil_step.argtypes = [ctypes.c_void_p, ctypes.c_ulonglong, ctypes.c_void_p,
                             ctypes.c_void_p, ctypes.c_void_p]
    lib.sil_counters.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.sil_status_str.restype = ctypes.c_char_p
    lib.sil_status_str.argtypes = [ctypes.c_int]
    lib.sil_reference.argtypes = [ctypes.c_void_p, ctypes.c_ulonglong, ctypes.c_void_p]
    if path is None:
        _LIB = lib
    return lib


def firmware_verdict(data: bytes) -> str | None:
    """What the firmware's C loader and ctl_validate() say of PARAMS.json bytes: None when
    accepted, else the message naming the field."""
    lib = load_library()
    err = ctypes.create_string_buffer(512)
    handle = lib.sil_open(data, len(data), err, len(err))
    if not handle:
        return err.value.decode(errors="replace")
    lib.sil_close(handle)
    return None


class NativeHandle:
    """A C object this Python object owns (self._h, from self._lib): close() frees it with the
    library function named by _free, once; a with block's end and garbage collection too."""

    _free = ""
    _h: ctypes.c_void_p | None = None
    _lib: ctypes.CDLL

    def close(self) -> None:
        """Free the C object (a second call does nothing)."""
        if getattr(self, "_h", None):
            getattr(self._lib, self._free)(self._h)
            self._h = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()


class SilController(NativeHandle):
    """One firmware controller instance, configured from a PARAMS dict (or JSON text)."""

    _free = "sil_close"

    def __init__(self, params: dict[str, Any] | str, lib_path: str | Path | None = None) -> None:
        self._lib = load_library(lib_path)
        text = params if isinstance(params, str) else json.dumps(params)
        data = text.encode("utf-8", errors="surrogatepass")
        err = ctypes.create_string_buffer(512)
        handle = self._lib.sil_open(data, len(data), err, len(err))
        if not handle:
            raise ValueError(f"controller parameters rejected: {err.value.decode()}")
        self._h: ctypes.c_void_p | None = ctypes.c_void_p(handle)
        self.order: int = self._lib.sil_order(self._h)
        ncol = self._lib.sil_columns(self._h)
        self.columns: list[str] = [self._lib.sil_column_name(self._h, i).decode()
                                   for i in range(ncol)]
        self.index = {name: i for i, name in enumerate(self.columns)}
        self._x = (ctypes.c_double * self.order)()
        self._yd = (ctypes.c_double * (self.order + 1))()
        self.record = np.zeros(ncol)
        self._rec_ptr = self.record.ctypes.data_as(ctypes.c_void_p)
        self._u_idx = self.index["u"]

    def step(self, t_us: int, x: Sequence[float], yd: Sequence[float]) -> int:
        """One control period; returns the status (0 ok, < 0 rejected) and fills self.record."""
        xs, yds = self._x, self._yd
        for i in range(self.order):
            xs[i] = x[i]
        for i in range(self.order + 1):
            yds[i] = yd[i]
        return self._lib.sil_step(self._h, t_us, xs, yds, self._rec_ptr)

    def reference(self, t_us: int) -> list[float]:
        """y_d^(0..n) at t_us from the firmware's own reference generator
        (firmware/control/reference.c),
        configured by the parameters' "reference" section."""
        self._lib.sil_reference(self._h, t_us, self._yd)
        return list(self._yd)

    @property
    def u(self) -> float:
        """Command of the last step."""
        return float(self.record[self._u_idx])

    def counters(self) -> dict[str, int]:
        """Event counters (ctl_counters_t)."""
        buf = (ctypes.c_ulonglong * len(COUNTER_NAMES))()
        self._lib.sil_counters(self._h, buf)
        return dict(zip(COUNTER_NAMES, (int(v) for v in buf)))

    def status_str(self, status: int) -> str:
        """English name of a status code."""
        return self._lib.sil_status_str(status).decode()

