"""Closed-loop runs: the plant (numpy/RK4) and a controller stepped together, period by period.

A controller is anything with ``step(t_us, x, yd) -> status``, a ``record`` array after each
step, ``columns``/``index`` naming the record's entries, and ``counters()``: the firmware
through SIL (host_sim.sil.native.SilController) or the numpy law (host_sim.sil.numpy_law).
The loop: at t_k the controller reads x(t_k) and y_d^(0..n)(t_k); its u is held over
[t_k, t_k + Ts) while RK4 integrates the plant with the disturbance.

The scenario's [reference] is written into the parameters' "reference" section, so the
firmware generates y_d itself (as it does on the bus); a controller without a reference
generator of its own (the numpy law) gets y_d from host_sim.sil.reference_signal.
"""
from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from host_sim.plant.disturbance import make_disturbance
from host_sim.plant.from_scenario import make_plant
from host_sim.sil import params as params_mod
from host_sim.sil.reference_signal import make_reference
from host_sim.sil.scenario import Case, Scenario, case_params  # noqa: F401 - re-exported
from host_sim.support.atomic import savetxt_atomic, write_text_atomic
from host_sim.support.interrupt import INTERRUPTIONS, signal_name


class Controller(Protocol):
    """What the runner needs from a controller."""

    columns: list[str]
    index: dict[str, int]
    record: np.ndarray

    def step(self, t_us: int, x: Sequence[float], yd: Sequence[float]) -> int: ...

    def counters(self) -> dict[str, int]: ...


@dataclass
class RunResult:
    """Everything a run logged, one row per control period."""

    scenario: str
    case: str
    title: str
    params: dict[str, Any]
    t: np.ndarray            # s
    x: np.ndarray            # (N, n) plant state at t_k
    yd: np.ndarray           # (N, n+1) reference and derivatives at t_k
    d: np.ndarray            # disturbance at t_k
    record: np.ndarray       # (N, columns) controller outputs
    columns: list[str]
    counters: dict[str, int]
    wall_s: float
    extra: dict[str, Any] = field(default_factory=dict)
    steps_planned: int = 0
    interrupted: str | None = None   # the signal's name when a signal ended the run early
    x_measured: np.ndarray | None = None  # (N, n) what the controller saw, if not x (noise)

    @property
    def x_in(self) -> np.ndarray:
        """The states the controller was given: x plus the measurement noise, if any."""
        return self.x if self.x_measured is None else self.x_measured

    @property
    def stem(self) -> str:
        """The file name stem: the case, with '.partial' for an interrupted run."""
        return f"{self.case}.partial" if self.interrupted else self.case

    def col(self, name: str) -> np.ndarray:
        """One controller output column over the run."""
        return self.record[:, self.columns.index(name)]

    def theta(self, net: str) -> np.ndarray:
        """(N, size) estimates of network 'f' or 'g'."""
        idx = [i for i, c in enumerate(self.columns) if c.startswith(f"theta_{net}_")]
        return self.record[:, idx]

    def inputs_csv(self, path: str | Path) -> None:
        """Write the controller's inputs in ctl_replay's format (t, x1..xn, yd0..ydn)."""
        n = self.x.shape[1]
        header = ["t"] + [f"x{i + 1}" for i in range(n)] + [f"yd{i}" for i in range(n + 1)]
        data = np.hstack([self.t[:, None], self.x_in, self.yd])
        savetxt_atomic(Path(path), data, delimiter=",", header=",".join(header), comments="",
                       fmt="%.17g")

    def params_json(self, path: str | Path) -> None:
        """Write the parameters this run used (the scenario's, with the case's overrides)."""
        params_mod.save(self.params, path)

    def save(self, folder: Path) -> list[Path]:
        """Write <case>.csv (outputs), <case>_inputs.csv and <case>_params.json, which replay
        the run with build/host/ctl_replay <case>_params.json < <case>_inputs.csv. Each file
        appears whole or not at all. An interrupted run writes <case>.partial.* instead, and
        <case>.partial.json saying where it stopped."""
        paths = [folder / f"{self.stem}.csv", folder / f"{self.stem}_inputs.csv",
                 folder / f"{self.stem}_params.json"]
        self.outputs_csv(paths[0])
        self.inputs_csv(paths[1])
        self.params_json(paths[2])
        if self.interrupted:
            note = {"case": self.case, "interrupted_by": self.interrupted,
                    "interrupted_at_step": len(self.t), "steps_planned": self.steps_planned,
                    "t_s": float(self.t[-1]) if len(self.t) else None}
            paths.append(folder / f"{self.stem}.json")
            write_text_atomic(paths[-1], json.dumps(note, indent=1) + "\n")
        return paths

    def outputs_csv(self, path: str | Path) -> None:
        """Write the state, the reference and every controller output."""
        n = self.x.shape[1]
        header = ([f"x{i + 1}" for i in range(n)] + [f"yd{i}" for i in range(n + 1)] + ["d"]
                  + self.columns)
        data = np.hstack([self.x, self.yd, self.d[:, None], self.record])
        savetxt_atomic(Path(path), data, delimiter=",", header=",".join(header), comments="",
                       fmt="%.9g")


def constant_g(spec: dict[str, Any], model: Any) -> float | None:
    """The true plant's g where it is a constant (for the figures), else None."""
    kind = spec.get("model")
    if kind == "msd":
        return float(model.k) / float(model.m)
    if kind == "linear":
        return float(model.b)
    if kind == "file" and getattr(model, "g_expr", None) is not None:
        states = {f"x{i + 1}" for i in range(model.order)}
        if not {str(s) for s in model.g_expr.free_symbols} & states:
            return float(model.g([0.0] * model.order, model.values(spec.get("parameters"))))
    return None


def run_case(scenario: Scenario, case: Case, make_controller: Callable[[dict], Controller],
             params: dict[str, Any] | None = None, progress: bool = False) -> RunResult:
    """Run one case of a scenario and return the log."""
    p = case_params(scenario, case, params)
    plant, model = make_plant(scenario.plant)
    n = plant.order
    if p["order"] != n:
        raise ValueError(f"{scenario.path}: plant order {n} but the controller's order is "
                         f"{p['order']} ({scenario.params_path})")
    ref = make_reference(scenario.reference)
    dist = make_disturbance(scenario.disturbance, case.pulses)
    ctl = make_controller(p)
    ts = float(p["ts_s"])
    ts_us = int(round(ts * 1e6))
    steps = int(round(scenario.duration_s / ts))
    x0 = [float(v) for v in scenario.plant.get("x0", [0.0] * n)]
    if len(x0) != n:
        raise ValueError(f"{scenario.path}: [plant] x0 needs {n} values, got {len(x0)}")
    t_log = np.arange(steps) * ts
    x_log = np.empty((steps, n))
    xm_log = np.empty((steps, n)) if dist.measurement_noise else None
    yd_log = np.empty((steps, n + 1))
    d_log = np.empty(steps)
    rec = np.empty((steps, len(ctl.columns)))
    u_idx = ctl.index["u"]
    reference = getattr(ctl, "reference", None) or (lambda t_us: ref.derivatives(t_us * 1e-6, n))
    x = x0
    start = time.perf_counter()
    report_every = max(steps // 10, 1)
    done = 0
    interrupted: str | None = None
    try:
        for k in range(steps):
            t = k * ts
            yd = reference(k * ts_us)
            xm = dist.measured(x)
            ctl.step(k * ts_us, xm, yd)
            r = ctl.record
            if xm_log is not None:
                xm_log[k] = xm
            rec[k] = r
            x_log[k] = x
            yd_log[k] = yd
            dist.begin_period(k)
            d_log[k] = dist(t)
            done = k + 1  # the row is whole: the period's inputs, outputs and disturbance
            x = plant.step(x, float(r[u_idx]), t, ts, scenario.substeps, dist)
            if progress and (k + 1) % report_every == 0:
                print(f"  {case.name}: {100 * (k + 1) // steps:3d}%  t = {t + ts:6.2f} s",
                      file=sys.stderr, flush=True)
    except INTERRUPTIONS as exc:
        interrupted = signal_name(exc)
    wall = time.perf_counter() - start
    extra: dict[str, Any] = {}
    g_true = constant_g(scenario.plant, model)
    if g_true is not None:
        extra["g_true"] = g_true
    if dist.pulses:
        extra["pulse_plateau_s"] = (min(q.start_s + q.rise_s for q in dist.pulses),
                                    max(q.end_s - q.rise_s for q in dist.pulses))
    return RunResult(scenario=scenario.name, case=case.name, title=case.title, params=p,
                     t=t_log[:done], x=x_log[:done], yd=yd_log[:done], d=d_log[:done],
                     record=rec[:done], columns=list(ctl.columns), counters=ctl.counters(),
                     wall_s=wall, extra=extra, steps_planned=steps, interrupted=interrupted,
                     x_measured=None if xm_log is None else xm_log[:done])
