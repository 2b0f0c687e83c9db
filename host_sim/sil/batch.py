"""Batched SIL: many closed-loop runs of one controller file stepped together (issue 11's
engine).

The controllers are the firmware's own, many ctl_t instances stepped by one C call per
period (tools/c/ctl_batch.c); the plants are a plant file's f and g evaluated with numpy
across the runs, integrated with the same RK4 and sub-steps as host_sim.plant.dynamics, in the same
order of operations. A batch therefore gives each run its one-run SIL trajectory to round-off
(bit for bit where f and g use arithmetic only; numpy's sin or exp may differ from math's in
the last place). tests/py/test_batch.py checks it.

The states are held as n rows of `runs` values (one contiguous array per state), so each
numpy call works on a whole row; the per-period cost is a few hundred numpy calls whatever
the batch size, so large batches pay little per run. With keep=False nothing grows with the
run's length: the metrics a campaign needs are accumulated period by period (BatchMetrics)
and the noise streams are drawn in blocks.
"""
from __future__ import annotations

import ctypes
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from host_sim.plant import compiled
from host_sim.plant.disturbance import make_disturbance
from host_sim.plant.plantfile import PlantModel
from host_sim.sil import chunk
from host_sim.sil import params as params_mod
from host_sim.sil.native import COUNTER_NAMES, NativeHandle, load_library
from host_sim.sil.runner import case_params
from host_sim.sil.scenario import Case, Scenario

NOISE_BLOCK = 1024  # periods of noise drawn at a time


def _bind(lib: ctypes.CDLL) -> None:
    if getattr(lib, "_batch_bound", False):
        return
    vp = ctypes.c_void_p
    lib.sil_batch_open.restype = vp
    lib.sil_batch_open.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint,
                                   ctypes.c_char_p, ctypes.c_size_t]
    lib.sil_batch_close.argtypes = [vp]
    lib.sil_batch_set_amplitudes.argtypes = [vp, ctypes.c_uint, vp, ctypes.c_uint]
    lib.sil_batch_set_amplitudes.restype = ctypes.c_int
    lib.sil_batch_step.argtypes = [vp, ctypes.c_ulonglong, vp, vp, vp, vp, vp, vp]
    lib.sil_batch_step.restype = None
    lib.sil_batch_counters.argtypes = [vp, ctypes.c_uint, vp]
    lib._batch_bound = True  # type: ignore[attr-defined]


class BatchController(NativeHandle):
    """count instances of the controller of one PARAMS.json, stepped together."""

    _free = "sil_batch_close"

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
        self.order = n = int(params["order"])
        self.yd = np.zeros((n + 1, count))     # each run's y_d^(0..n), one row per derivative
        self.u = np.zeros(count)
        self.s = np.zeros(count)
        self.flags = np.zeros(count, dtype=np.uintc)
        self.status = np.zeros(count, dtype=np.intc)
        self._ptrs = [a.ctypes.data for a in (self.yd, self.u, self.s, self.flags,
                                                self.status)]

    def set_amplitudes(self, i: int, amplitude: Sequence[float]) -> None:
        """Run i's reference amplitudes (as if its PARAMS.json said so)."""
        a = np.ascontiguousarray(amplitude, dtype=float)
        rc = self._lib.sil_batch_set_amplitudes(self._h, i, a.ctypes.data, len(a))
        if rc == -1:
            raise ValueError(f"run {i}: expected {len(a)} amplitudes for a run in "
                             f"0..{self.count - 1} and the file's number of sines")
        if rc == -2:
            raise ValueError(f"run {i}: reference amplitudes {list(a)} make the reference "
                             "invalid (not finite)")

    def step(self, t_us: int, x: np.ndarray) -> None:
        """One period of every run; x is (n, count), C-contiguous float64, one row per
        state. Fills yd, u, s, flags and status."""
        if x.shape != (self.order, self.count) or not x.flags.c_contiguous \
                or x.dtype != np.float64:
            raise ValueError(f"states must be a C-contiguous float64 array of shape "
                             f"{(self.order, self.count)}, got {x.shape} {x.dtype}")
        self._lib.sil_batch_step(self._h, t_us, x.ctypes.data, *self._ptrs)

    def counters(self, i: int) -> dict[str, int]:
        """The event counters of run i."""
        out = (ctypes.c_ulonglong * 10)()
        if self._lib.sil_batch_counters(self._h, i, out) < 0:
            raise IndexError(f"run {i} outside 0..{self.count - 1}")
        return dict(zip(COUNTER_NAMES, (int(v) for v in out)))



@dataclass
class BatchMetrics:
    """Per-run metrics accumulated while a batch runs (arrays of one value per run)."""

    peak_s: np.ndarray      # max |S| at t >= transient (NaN once the run went non-finite)
    sum_e2: np.ndarray      # sum of e^2 = (x1 - y_d)^2 at t >= transient
    n_after: int            # periods at t >= transient
    limited: np.ndarray     # periods with u at u_min or u_max (all periods)
    steps: int


@dataclass
class BatchResult:
    """The runs of a batch. With keep, whole trajectories: (steps, runs, ...) arrays."""

    t: np.ndarray
    metrics: BatchMetrics
    counters: list[dict[str, int]] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)  # controller, plant, metrics
    engine: str = "numpy"  # "compiled C", or numpy and why
    x: np.ndarray | None = None        # (steps, runs, n) true states
    yd: np.ndarray | None = None       # (steps, runs, n + 1)
    u: np.ndarray | None = None        # (steps, runs)
    s: np.ndarray | None = None
    flags: np.ndarray | None = None
    status: np.ndarray | None = None


class _Noise:
    """Per-run noise streams drawn NOISE_BLOCK periods at a time, each the very stream a
    one-run DisturbanceModel with that seed draws (process noise, then measurement noise)."""

    def __init__(self, seeds: Sequence[int], noise: float, measure: Sequence[float],
                 steps: int) -> None:
        self.noise, self.w, self.steps = noise, np.asarray(measure, dtype=float), steps
        self.runs = len(seeds)
        self.rng = [np.random.default_rng(s) for s in seeds] if noise > 0 else []
        self.rng_m = [np.random.default_rng([s, 1]) for s in seeds] if self.w.size else []
        self.start = -NOISE_BLOCK
        self.d = np.zeros((1, self.runs))
        self.v = np.zeros((1, self.w.size, self.runs))

    def _refill(self, k: int) -> None:
        self.start = k
        m = min(NOISE_BLOCK, self.steps - k)
        if self.rng:
            self.d = np.stack([g.uniform(-self.noise, self.noise, m) for g in self.rng], axis=1)
        if self.rng_m:
            self.v = np.stack([g.uniform(-self.w, self.w, (m, self.w.size))
                               for g in self.rng_m], axis=2)

    def at(self, k: int) -> tuple[np.ndarray | float, np.ndarray | None]:
        """Period k's process noise (per run) and measurement noise (n, runs) or None."""
        if k - self.start >= NOISE_BLOCK:
            self._refill(k)
        j = k - self.start
        return (self.d[j] if self.rng else 0.0), (self.v[j] if self.rng_m else None)


def parameter_rows(model: PlantModel, values: Sequence[Mapping[str, float]]
                   ) -> dict[str, np.ndarray]:
    """Each parameter's value in every run (run i: values[i], the others nominal), as one
    array per parameter."""
    pv = [model.values(v) for v in values]
    return {k: np.array([v[k] for v in pv]) for k in pv[0]}


def vector_fg(model: PlantModel, par: dict[str, np.ndarray], runs: int
               ) -> tuple[Callable[[list[np.ndarray]], np.ndarray],
                          Callable[[list[np.ndarray]], np.ndarray]]:
    """f(xs) and g(xs) over the runs, xs a list of n state rows, parameters bound."""
    def full(v: Any) -> np.ndarray:
        a = np.asarray(v, dtype=float)
        return a if a.shape == (runs,) else np.broadcast_to(a, (runs,)).astype(float)

    if model.vector is not None:
        fn, gn = model.vector
        pv = [par[k] for k in model.spec.parameters]
        return (lambda xs: full(fn(*xs, *pv))), (lambda xs: full(gn(*xs, *pv)))
    f, g = model.f, model.g
    return (lambda xs: full(f(xs, par))), (lambda xs: full(g(xs, par)))


class _VectorPlant:
    """The plant file's x_n' = f + g u + d for all runs at once, and one control period of
    RK4 with u held: PhaseVariablePlant.step's operations, in its order, on rows of runs."""

    def __init__(self, model: PlantModel, par: dict[str, np.ndarray], runs: int, ts: float,
                 substeps: int, bias: np.ndarray, sines: list[Any], pulses: list[Any]) -> None:
        self.f, self.g = vector_fg(model, par, runs)
        self.g_fixed = None if model.depends_on_state("g") else self.g(
            [np.zeros(runs)] * model.order)
        self.n, self.ts, self.sub, self.h = model.order, ts, substeps, ts / substeps
        self.bias, self.sines, self.pulses = bias, sines, pulses

    def disturbance(self, t: float, base: np.ndarray) -> np.ndarray:
        """d(t) per run from base = bias + noise_k: host_sim.plant.disturbance's order of sums."""
        d = base
        for a, w, ph in self.sines:
            d = d + a * math.sin(w * t + ph)
        for q, amp in self.pulses:  # Pulse.value with per-run amplitudes
            if q.start_s <= t < q.end_s:
                if q.rise_s <= 0.0:
                    d = d + amp
                else:
                    d = d + amp * min((t - q.start_s) / q.rise_s, (q.end_s - t) / q.rise_s, 1.0)
        return d

    def period(self, xs: list[np.ndarray], u: np.ndarray, t: float,
               noise_k: np.ndarray | float) -> list[np.ndarray]:
        """The states (one row per state) one control period after t, u held."""
        n, h = self.n, self.h
        hh, h6 = 0.5 * h, h / 6.0
        base = self.bias + noise_k
        gu = None if self.g_fixed is None else self.g_fixed * u
        cache: dict[float, np.ndarray] = {}

        def d(tt: float) -> np.ndarray:
            v = cache.get(tt)
            if v is None:
                v = cache[tt] = self.disturbance(tt, base)
            return v

        def accel(x: list[np.ndarray], dv: np.ndarray) -> np.ndarray:
            if gu is not None:
                return self.f(x) + gu + dv
            return self.f(x) + self.g(x) * u + dv

        for i in range(self.sub):  # RK4, as PhaseVariablePlant._rk4
            ti = t + i * h
            k1 = xs[1:] + [accel(xs, d(ti))]
            x2 = [xs[j] + hh * k1[j] for j in range(n)]
            dm = d(ti + hh)
            k2 = x2[1:] + [accel(x2, dm)]
            x3 = [xs[j] + hh * k2[j] for j in range(n)]
            k3 = x3[1:] + [accel(x3, dm)]
            x4 = [xs[j] + h * k3[j] for j in range(n)]
            k4 = x4[1:] + [accel(x4, d(ti + h))]
            xs = [xs[j] + h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) for j in range(n)]
        return xs


def run_batch(scenario: Scenario, case: Case, model: PlantModel,
              values: Sequence[Mapping[str, float]], params: dict[str, Any] | None = None,
              x0: np.ndarray | None = None, noise_seeds: Sequence[int] | None = None,
              dist_scale: np.ndarray | None = None,
              amplitudes: np.ndarray | None = None, keep: bool = True,
              engine: str = "auto") -> BatchResult:
    """Run len(values) closed loops of the scenario's case together, run i on the plant file
    with parameter values values[i] (the others nominal), from x0[i] (default: the scenario's
    x0), with its noise drawn from noise_seeds[i] (default: the scenario's seed), its bias,
    sine and pulse amplitudes scaled by dist_scale[i] (default 1) and its reference
    amplitudes amplitudes[i] (default: the scenario's). keep=False keeps the metrics only,
    and then runs the whole batch in C (host_sim.sil.chunk) when the plant compiles
    (engine "auto"; "compiled" insists, "numpy" keeps this module's numpy loop); the
    result's engine says which ran and why."""
    p = case_params(scenario, case, params)
    n = model.order
    runs = len(values)
    if runs < 1:
        raise ValueError("a batch needs at least one run")
    if int(p["order"]) != n:
        raise ValueError(f"plant order {n} but the controller's order is {p['order']}")
    par = parameter_rows(model, values)
    ts = float(p["ts_s"])
    ts_us = int(round(ts * 1e6))
    steps = int(round(scenario.duration_s / ts))
    sub = scenario.substeps
    dist = make_disturbance(scenario.disturbance, case.pulses)
    if dist.measurement_noise and len(dist.measurement_noise) != n:
        raise ValueError(f"{scenario.path}: measurement_noise needs {n} values, got "
                         f"{len(dist.measurement_noise)}")
    seeds = list(noise_seeds) if noise_seeds is not None else [dist.seed] * runs
    noise = _Noise(seeds, dist.noise, dist.measurement_noise, steps)
    x_init = np.array(x0, dtype=float) if x0 is not None else np.tile(
        np.array(scenario.plant.get("x0", [0.0] * n), dtype=float), (runs, 1))
    X = np.ascontiguousarray(x_init.T)            # (n, runs)
    t_axis = np.arange(steps) * ts
    out = BatchResult(t=t_axis, metrics=BatchMetrics(
        peak_s=np.zeros(runs), sum_e2=np.zeros(runs), n_after=0,
        limited=np.zeros(runs, dtype=np.int64), steps=steps))
    if keep:
        keep_x, keep_yd = np.empty((steps, runs, n)), np.empty((steps, runs, n + 1))
        keep_u, keep_s = np.empty((steps, runs)), np.empty((steps, runs))
        keep_flags = np.empty((steps, runs), dtype=np.uintc)
        keep_status = np.empty((steps, runs), dtype=np.intc)
        out.x, out.yd, out.u, out.s = keep_x, keep_yd, keep_u, keep_s
        out.flags, out.status = keep_flags, keep_status

    scale = np.ones(runs) if dist_scale is None else np.asarray(dist_scale, dtype=float)
    bias = dist.bias * scale
    sines = [(a * scale, w, ph) for a, w, ph in zip(dist.sine_amplitude,
                                                    dist.sine_omega_rad_s, dist.sine_phase_rad)]
    pulses = [(q, q.amplitude * scale) for q in dist.pulses]

    plant = _VectorPlant(model, par, runs, ts, sub, bias, sines, pulses)
    transient = float(scenario.transient_s)
    u_min, u_max = params_mod.actuator_range(p)
    m = out.metrics
    t_ctl = t_plant = t_met = 0.0
    clock = time.perf_counter
    fg, out.engine = (None, "numpy (trajectories kept)") if keep else (
        (None, "numpy (asked for)") if engine == "numpy" else compiled.load(model))
    if fg is None and engine == "compiled":
        raise ValueError(f"{model.path}: the plant does not compile: {out.engine}")
    if fg is None and not out.engine.startswith("numpy"):
        out.engine = f"numpy: {out.engine}"
    with BatchController(p, runs) as ctl, np.errstate(all="ignore"):
        if amplitudes is not None:
            for i, a in enumerate(np.asarray(amplitudes, dtype=float)):
                ctl.set_amplitudes(i, a)
        if fg is not None:  # one C call per block of periods: ctl_chunk.c
            t_ctl = chunk.run(ctl, fg, list(model.spec.parameters), par, X.T.copy(), steps,
                              ts, ts_us, sub, transient, (u_min, u_max), bias, sines, pulses,
                              noise, m, NOISE_BLOCK)
            out.counters = [ctl.counters(i) for i in range(runs)]
            out.seconds = {"compiled loop": t_ctl}
            return out
        for k in range(steps):
            t = k * ts
            c0 = clock()
            nk, vk = noise.at(k)
            Xm = X if vk is None else np.ascontiguousarray(X + vk)
            ctl.step(k * ts_us, Xm)
            c1 = clock()
            u = ctl.u  # held over the period (the next step overwrites it)
            if keep:
                keep_x[k], keep_yd[k] = X.T, ctl.yd.T
                keep_u[k], keep_s[k], keep_flags[k], keep_status[k] = (u, ctl.s, ctl.flags,
                                                                      ctl.status)
            if t >= transient:
                np.fmax(m.peak_s, np.abs(ctl.s), out=m.peak_s)
                m.peak_s[~np.isfinite(X).all(axis=0)] = np.nan  # diverged: no peak
                e = X[0] - ctl.yd[0]
                m.sum_e2 += e * e
                m.n_after += 1
            m.limited += (u >= u_max) | (u <= u_min)
            c2 = clock()
            xs = plant.period(list(X), u, t, nk)
            X = np.stack(xs)
            c3 = clock()
            t_ctl += c1 - c0
            t_met += c2 - c1
            t_plant += c3 - c2
        out.counters = [ctl.counters(i) for i in range(runs)]
    out.seconds = {"controller": t_ctl, "plant": t_plant, "metrics": t_met}
    return out
