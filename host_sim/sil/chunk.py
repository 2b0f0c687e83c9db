"""A batch's closed loops in one C call per block of periods (tools/c/ctl_chunk.c): the
campaign path of host_sim.sil.batch when the plant compiles (host_sim.plant.compiled).

Python draws each run's noise for a block (batch._Noise: the very streams of a one-run SIL)
and calls sil_chunk_advance once per block of NOISE_BLOCK periods; the controllers, plants,
reference and metrics of all runs and periods run in C. The metrics are those of
batch.run_batch's numpy path, bit for bit (tests/py/test_compiled_plant.py).
"""
from __future__ import annotations

import ctypes
import time
from typing import Any

import numpy as np

from host_sim.sil.native import load_library

_D = ctypes.c_double
_PD = ctypes.POINTER(_D)


class _Chunk(ctypes.Structure):
    """sil_chunk_t of ctl_chunk.c, field for field."""

    _fields_ = [("n", ctypes.c_uint), ("n_par", ctypes.c_uint), ("substeps", ctypes.c_uint),
                ("n_sines", ctypes.c_uint), ("n_pulses", ctypes.c_uint),
                ("ts_us", ctypes.c_ulonglong), ("ts", _D), ("transient_s", _D),
                ("u_min", _D), ("u_max", _D),
                ("par", ctypes.c_void_p), ("bias", ctypes.c_void_p),
                ("sine_amp", ctypes.c_void_p), ("sine_w", ctypes.c_void_p),
                ("sine_ph", ctypes.c_void_p), ("pulse_t", ctypes.c_void_p),
                ("pulse_amp", ctypes.c_void_p), ("x", ctypes.c_void_p),
                ("peak_s", ctypes.c_void_p), ("sum_e2", ctypes.c_void_p),
                ("limited", ctypes.c_void_p), ("fg", ctypes.c_void_p)]


def _bind(lib: ctypes.CDLL) -> None:
    if getattr(lib, "_chunk_bound", False):
        return
    vp = ctypes.c_void_p
    lib.sil_chunk_advance.argtypes = [vp, ctypes.POINTER(_Chunk), ctypes.c_ulonglong,
                                      ctypes.c_uint, vp, vp]
    lib.sil_chunk_advance.restype = ctypes.c_int
    lib._chunk_bound = True  # type: ignore[attr-defined]


def _ptr(a: np.ndarray | None) -> int | None:
    return None if a is None or a.size == 0 else a.ctypes.data


def run(ctl: Any, fg: Any, names: list[str], par: dict[str, np.ndarray], x: np.ndarray,
        steps: int, ts: float, ts_us: int, substeps: int, transient: float, u_range: tuple,
        bias: np.ndarray, sines: list[Any], pulses: list[Any], noise: Any, m: Any,
        block: int) -> float:
    """All steps of every run of ctl (a batch.BatchController) on the compiled plant fg,
    from x (runs, n), accumulating into the metrics m (batch.BatchMetrics). Returns the
    seconds spent in C."""
    lib = load_library()
    _bind(lib)
    runs, n = x.shape
    keep: list[np.ndarray] = []  # every array C reads lives until the end

    def arr(a: Any, dtype: Any = np.float64) -> np.ndarray:
        out = np.ascontiguousarray(a, dtype=dtype)
        keep.append(out)
        return out

    xs = arr(x)
    parm = arr(np.stack([par[k] for k in names], axis=1) if names else np.zeros((runs, 1)))
    c = _Chunk(n=n, n_par=len(names), substeps=substeps, n_sines=len(sines),
               n_pulses=len(pulses), ts_us=ts_us, ts=ts, transient_s=transient,
               u_min=float(u_range[0]), u_max=float(u_range[1]))
    c.par, c.bias, c.x = _ptr(parm), _ptr(arr(np.broadcast_to(bias, (runs,)))), _ptr(xs)
    c.sine_amp = _ptr(arr([np.broadcast_to(a, (runs,)) for a, _, _ in sines]))
    c.sine_w = _ptr(arr([w for _, w, _ in sines]))
    c.sine_ph = _ptr(arr([ph for _, _, ph in sines]))
    c.pulse_t = _ptr(arr([(q.start_s, q.end_s, q.rise_s) for q, _ in pulses]))
    c.pulse_amp = _ptr(arr([np.broadcast_to(a, (runs,)) for _, a in pulses]))
    c.peak_s, c.sum_e2 = _ptr(m.peak_s), _ptr(m.sum_e2)
    c.limited = _ptr(m.limited)
    c.fg = ctypes.cast(fg, ctypes.c_void_p).value
    spent = 0.0
    for k0 in range(0, steps, block):
        mm = min(block, steps - k0)
        noise._refill(k0)  # exactly the periods k0 .. k0 + mm - 1
        # run-major, as the C loop reads them
        d = np.ascontiguousarray(noise.d[:mm].T) if noise.rng else None
        v = np.ascontiguousarray(noise.v[:mm].transpose(2, 0, 1)) if noise.rng_m else None
        t0 = time.perf_counter()
        after = lib.sil_chunk_advance(ctl._h, ctypes.byref(c), k0, mm, _ptr(d), _ptr(v))
        spent += time.perf_counter() - t0
        if after < 0:
            raise ValueError("sil_chunk_advance refused the chunk (order, substeps or block)")
        m.n_after += after
    x[:] = xs
    return spent
