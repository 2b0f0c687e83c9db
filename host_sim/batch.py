"""Batched SIL: many closed-loop runs of one controller file stepped together (issue 11's
engine, first part).

The controllers are the firmware's own, many ctl_t instances stepped by one C call per
period (tools/c/ctl_batch.c); the plants are a plant file's f and g evaluated with numpy
across the runs, integrated with the same RK4 and sub-steps as host_sim.plant, in the same
order of operations. A batch therefore gives each run's one-run SIL trajectory to round-off
(bit for bit where f and g use arithmetic only; numpy's sin or exp may differ from math's in
the last place). tests/py/test_batch.py checks it.
"""
from __future__ import annotations

import ctypes
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .disturbance import make_disturbance
from .plantfile import PlantModel
from .runner import case_params
from .scenario import Case, Scenario
from .sil import COUNTER_NAMES, load_library


def _bind(lib: ctypes.CDLL) -> None:
    if getattr(lib, "_batch_bound", False):
        return
    lib.sil_batch_open.restype = ctypes.c_void_p
    lib.sil_batch_open.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint,
                                   ctypes.c_char_p, ctypes.c_size_t]
    lib.sil_batch_close.argtypes = [ctypes.c_void_p]
    lib.sil_batch_reference.argtypes = [ctypes.c_void_p, ctypes.c_ulonglong, ctypes.c_void_p]
    vp = ctypes.c_void_p
    lib.sil_batch_step.argtypes = [vp, ctypes.c_ulonglong, vp, vp, vp, vp, vp, vp]
    lib.sil_batch_step.restype = None
    lib.sil_batch_counters.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p]
    lib._batch_bound = True  # type: ignore[attr-defined]


class BatchController:
    """count instances of the controller of one PARAMS.json, stepped together."""

    def __init__(self, params: dict[str, Any], count: int) -> None:
        self._h: ctypes.c_void_p | None = None
        self._lib = load_library()
        _bind(self._lib)
        data = json.dumps(params).encode()
        err = ctypes.create_string_buffer(512)
        handle = self._lib.sil_batch_open(data, len(data), count, err, len(err))
        if not handle:
            raise ValueError(f"controller parameters rejected: {err.value.decode()}")
        self._h = ctypes.c_void_p(handle)
        self.count = count
        self.order = int(params["order"])
        self._yd = np.zeros(self.order + 1)
        self.u = np.zeros(count)
        self.s = np.zeros(count)
        self.flags = np.zeros(count, dtype=np.uintc)
        self.status = np.zeros(count, dtype=np.intc)

    def reference(self, t_us: int) -> np.ndarray:
        """The firmware's y_d^(0..n) at t_us (shared by every run)."""
        self._lib.sil_batch_reference(self._h, t_us, self._yd.ctypes.data)
        return self._yd

    def step(self, t_us: int, x: np.ndarray) -> None:
        """One period of every run; x is (count, n). Fills u, s, flags and status."""
        xc = np.ascontiguousarray(x, dtype=float)
        yd = self.reference(t_us)
        self._lib.sil_batch_step(self._h, t_us, xc.ctypes.data, yd.ctypes.data,
                                 self.u.ctypes.data, self.s.ctypes.data,
                                 self.flags.ctypes.data, self.status.ctypes.data)

    def counters(self, i: int) -> dict[str, int]:
        """The event counters of run i."""
        out = (ctypes.c_ulonglong * 10)()
        if self._lib.sil_batch_counters(self._h, i, out) < 0:
            raise IndexError(f"run {i} outside 0..{self.count - 1}")
        return dict(zip(COUNTER_NAMES, (int(v) for v in out)))

    def close(self) -> None:
        """Free the controllers."""
        if getattr(self, "_h", None) is not None:
            self._lib.sil_batch_close(self._h)
            self._h = None

    def __enter__(self) -> BatchController:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()


@dataclass
class BatchResult:
    """The runs of a batch: time, then (steps, runs, ...) arrays."""

    t: np.ndarray
    x: np.ndarray        # (steps, runs, n)
    yd: np.ndarray       # (steps, n + 1), shared
    u: np.ndarray        # (steps, runs)
    s: np.ndarray        # (steps, runs)
    flags: np.ndarray    # (steps, runs)
    status: np.ndarray   # (steps, runs)
    counters: list[dict[str, int]] = field(default_factory=list)


def run_batch(scenario: Scenario, case: Case, model: PlantModel,
              values: Sequence[Mapping[str, float]], params: dict[str, Any] | None = None,
              x0: np.ndarray | None = None, noise_seeds: Sequence[int] | None = None,
              dist_scale: np.ndarray | None = None) -> BatchResult:
    """Run len(values) closed loops of the scenario's case together, run i on the plant file
    with parameter values values[i] (the others nominal), from x0[i] (default: the scenario's
    x0), with its noise drawn from noise_seeds[i] (default: the scenario's seed) and its
    bias, sine and pulse amplitudes scaled by dist_scale[i] (default 1)."""
    p = case_params(scenario, case, params)
    n = model.order
    runs = len(values)
    if runs < 1:
        raise ValueError("a batch needs at least one run")
    if int(p["order"]) != n:
        raise ValueError(f"plant order {n} but the controller's order is {p['order']}")
    pv = [model.values(v) for v in values]
    par = {k: np.array([v[k] for v in pv]) for k in pv[0]}
    ts = float(p["ts_s"])
    ts_us = int(round(ts * 1e6))
    steps = int(round(scenario.duration_s / ts))
    sub = scenario.substeps
    h = ts / sub
    dist = make_disturbance(scenario.disturbance, case.pulses)
    seeds = list(noise_seeds) if noise_seeds is not None else [dist.seed] * runs
    noise = np.zeros((steps, runs))
    if dist.noise > 0:
        for i, seed in enumerate(seeds):  # the same stream a one-run DisturbanceModel draws
            noise[:, i] = np.random.default_rng(seed).uniform(-dist.noise, dist.noise, steps)
    x = np.array(x0, dtype=float) if x0 is not None else np.tile(
        np.array(scenario.plant.get("x0", [0.0] * n), dtype=float), (runs, 1))
    out = BatchResult(t=np.arange(steps) * ts, x=np.empty((steps, runs, n)),
                      yd=np.empty((steps, n + 1)), u=np.empty((steps, runs)),
                      s=np.empty((steps, runs)), flags=np.empty((steps, runs), dtype=np.uintc),
                      status=np.empty((steps, runs), dtype=np.intc))

    scale = np.ones(runs) if dist_scale is None else np.asarray(dist_scale, dtype=float)
    bias = dist.bias * scale
    sine_amp = [a * scale for a in dist.sine_amplitude]
    pulse_amp = [q.amplitude * scale for q in dist.pulses]

    def d_at(t: float, noise_k: np.ndarray) -> np.ndarray:
        d = bias + noise_k  # the order of host_sim.disturbance's sum
        for a, w, ph in zip(sine_amp, dist.sine_omega_rad_s, dist.sine_phase_rad):
            d = d + a * math.sin(w * t + ph)
        for q, amp in zip(dist.pulses, pulse_amp):  # Pulse.value with per-run amplitudes
            if q.start_s <= t < q.end_s:
                if q.rise_s <= 0.0:
                    d = d + amp
                else:
                    d = d + amp * min((t - q.start_s) / q.rise_s, (q.end_s - t) / q.rise_s, 1.0)
        return d

    def deriv(xs: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        cols = [xs[:, j] for j in range(n)]
        dx = np.empty_like(xs)
        dx[:, :-1] = xs[:, 1:]
        dx[:, -1] = (np.asarray(model.f(cols, par), dtype=float)
                     + np.asarray(model.g(cols, par), dtype=float) * u + d)
        return dx

    with BatchController(p, runs) as ctl:
        for k in range(steps):
            t = k * ts
            ctl.step(k * ts_us, x)
            out.x[k], out.yd[k] = x, ctl._yd
            out.u[k], out.s[k], out.flags[k], out.status[k] = (ctl.u, ctl.s, ctl.flags,
                                                              ctl.status)
            u = ctl.u.copy()
            nk = noise[k]
            for i in range(sub):  # RK4 with u held, as PhaseVariablePlant.step
                ti = t + i * h
                k1 = deriv(x, u, d_at(ti, nk))
                x2 = x + 0.5 * h * k1
                dm = d_at(ti + 0.5 * h, nk)
                k2 = deriv(x2, u, dm)
                x3 = x + 0.5 * h * k2
                k3 = deriv(x3, u, dm)
                x4 = x + h * k3
                k4 = deriv(x4, u, d_at(ti + h, nk))
                x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out.counters = [ctl.counters(i) for i in range(runs)]
    return out
