"""`host_sim design PLANT.toml`: from a plant file to a checked controller, for any order 1..4.

1. training: an RBF grid over the operating region, the f weights fitted by ridge least
   squares at the parameter values of [design] train_at (default: nominal);
2. boxes: the weights refitted at every corner of the parameter ranges and at range_draws
   random points inside them; each weight's box is the extremes widened by box_margin of the
   span (a weight that the ranges move by less than 1/1000 of the most moved one gets the
   median span of the others, centred on its value);
3. g (host_sim.design.g_network): a bias-only network (as in the paper's example) where g
   varies by at most 1.5x over the region, else RBF neurons on the f grid fitted with
   non-negative weights; boxes from the parameter ranges, widened, with Omega_delta kept away
   from zero (A7); g must keep one
   sign there: where it is negative the design is made for v = -u (actuator.input_sign = -1,
   the firmware negates the command at the actuator) and the boxes hold -g;
4. the design check (host_sim.design.gain_check), a complete PARAMS.json (the reference included), a
   scenario, a SIL run on the nominal plant, and a report (markdown and a figure) that says
   whether the plant file's tracking target holds.
"""
from __future__ import annotations

import itertools
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from host_sim.design.design_dbc import bus_range_warnings, signal_units, write_design_dbc
from host_sim.design.design_report import report_markdown
from host_sim.design.g_network import design_g, smallest_estimate
from host_sim.design.gain_check import gain_warnings
from host_sim.design.rules import resolve, tune
from host_sim.design.training import fit_weights, grid_centres, regressor_matrix, weight_boxes
from host_sim.design.verdict import causes, discrete_margin, last_line, layer_bound, run_figures
from host_sim.plant.plantfile import PlantModel
from host_sim.sil import params as params_mod
from host_sim.support.atomic import output_dir, write_text_atomic

DEFAULT_GRID = {1: [8], 2: [4, 2], 3: [2, 2, 2], 4: [2, 2, 2, 2]}
DEFAULT_SAMPLES = {1: 201, 2: 41, 3: 15, 4: 9}


@dataclass
class Trained:
    """What training produced for a plant file."""

    params: dict[str, Any]
    rms_error: float
    max_error: float
    f_scale: float


def _parameter_draws(model: PlantModel, draws: int, seed: int = 0) -> list[dict[str, float]]:
    """Every corner of the parameter ranges, the nominal values and random points inside."""
    names = list(model.spec.parameters)
    ranges = [model.spec.parameters[k].range for k in names]
    out = [dict(zip(names, c)) for c in itertools.product(*ranges)] if names else [{}]
    out.append(model.nominal())
    rng = np.random.default_rng(seed)
    for _ in range(draws if names else 0):
        out.append({k: float(rng.uniform(lo, hi)) for k, (lo, hi) in zip(names, ranges)})
    return out


def _depends_on(x: np.ndarray, i: int, domain: np.ndarray, fn: Any) -> bool:
    """Whether fn(samples) changes when state i is held at its region's centre."""
    held = x.copy()
    held[:, i] = 0.5 * (domain[i, 0] + domain[i, 1])
    a, b = fn(x), fn(held)
    return bool(np.max(np.abs(a - b)) > 1e-9 * max(float(np.max(np.abs(a))), 1e-300))


def input_sign(g_values: np.ndarray, model: PlantModel) -> float:
    """+1 when g > 0 over the region and the ranges, -1 when g < 0 there (the firmware then
    applies u = -v at the actuator, actuator.input_sign); g of both signs, or zero, cannot be
    controlled by this law (A1 needs |g| >= g_m > 0)."""
    if np.all(g_values > 0):
        return 1.0
    if np.all(g_values < 0):
        return -1.0
    raise ValueError(f"{model.path}: g changes sign or reaches 0 over the region and the "
                     f"ranges (from {float(g_values.min()):.4g} to {float(g_values.max()):.4g}); "
                     "the law needs |g| >= g_m > 0 everywhere (A1): narrow the region or the "
                     "ranges to where the input acts one way")


def training_samples(model: PlantModel) -> np.ndarray:
    """The (N, n) grid of states the f network is fitted on: samples per state over the
    operating region ([design] samples, default by order)."""
    d = model.spec.design
    per_axis = (d.samples if d is not None else None) or DEFAULT_SAMPLES[model.order]
    axes = [np.linspace(s.region[0], s.region[1], per_axis) for s in model.spec.states]
    return np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)


def train(model: PlantModel) -> Trained:
    """The controller's networks, boxes and gains for a plant file: its [design] values where
    it has them, the design rules (host_sim.design.rules) for the rest."""
    spec = model.spec
    d, why = resolve(model)
    assert d.u_max is not None and d.slew_per_s is not None and d.reference is not None
    n = model.order
    domain = np.array([s.region for s in spec.states], dtype=float)
    grid = d.grid or DEFAULT_GRID[n]
    if len(grid) != n or int(np.prod(grid)) > 16:
        raise ValueError(f"{model.path}: design.grid {grid} needs {n} counts whose product is "
                         "at most 16 (CTL_MAX_NEURONS)")
    centres, widths = grid_centres(domain, grid)
    widths = widths * d.width_factor
    per_axis = d.samples or DEFAULT_SAMPLES[n]
    x = training_samples(model)
    phi = regressor_matrix(x, centres, widths)
    xs = [x[:, i] for i in range(n)]

    def fit(p: dict[str, float]) -> np.ndarray:
        return fit_weights(phi, np.asarray(model.f(xs, p), dtype=float), d.ridge)

    train_at = model.values(d.train_at)
    theta0 = fit(train_at)
    y = np.asarray(model.f(xs, train_at), dtype=float)
    err = phi @ theta0 - y
    draws = _parameter_draws(model, d.range_draws)
    weights = np.array([fit(p) for p in draws] + [theta0])
    lower_f, upper_f = weight_boxes(weights.min(axis=0), weights.max(axis=0), d.box_margin,
                                    fallback_span=max(float(np.max(np.abs(y))), 1.0))
    delta_f = max(d.delta_fraction * float(np.median(upper_f - lower_f)), 1e-6)

    def g_raw_at(xx: np.ndarray, p: dict[str, float]) -> np.ndarray:
        return np.broadcast_to(np.asarray(model.g([xx[:, i] for i in range(n)], p),
                                          dtype=float), (len(xx),))

    def g_raw(p: dict[str, float]) -> np.ndarray:
        return g_raw_at(x, p)

    g_values = np.concatenate([g_raw(p) for p in draws])
    sign = input_sign(g_values, model)
    g_values = sign * g_values  # the gain of the law's input v = sign * u: > 0
    g_lo, g_hi = float(g_values.min()), float(g_values.max())
    depends = [_depends_on(x, i, domain, lambda xx: g_raw_at(xx, train_at))
               for i in range(n)]
    gd = design_g(x, domain, depends, d.width_factor, lambda p: sign * g_raw(p), train_at,
                  draws, d.box_margin, d.delta_fraction, d.g_m)
    ref = d.reference
    params: dict[str, Any] = {
        "format": params_mod.FORMAT,
        "comment": f"Generated by 'python -m host_sim design' from {model.path.name}; edit "
                   "the plant file, not this.",
        "order": n, "ts_s": d.ts_s, "lambda": d.lambda_, "k_s": d.k_s, "phi": d.phi,
        "s_lim": d.s_lim, "g_m": gd.g_m, "d": d.d,
        "d_f": d.d_f, "d_g": d.d_g, "adapt": True, "switching": True,
        "switching_mode": d.switching_mode, "u_safe": 0.0,
        "actuator": ({"input_sign": -1} if sign < 0 else {})
        | ({"u_min": d.u_min} if d.u_min is not None else {})
        | {"u_max": d.u_max, "slew_per_s": d.slew_per_s, "antiwindup": "freeze"},
        "f": {"centres": centres.round(9).tolist(), "sigma": widths.round(9).tolist(),
              "theta0": theta0.round(9).tolist(), "lower": lower_f.round(9).tolist(),
              "upper": upper_f.round(9).tolist(), "gamma": d.gamma_f,
              "delta": round(delta_f, 9)},
        "g": {**{k: v for k, v in gd.net.items() if k != "delta"}, "gamma": d.gamma_g,
              "delta": gd.net["delta"]},
        "reference": {"amplitude": list(ref.amplitude), "omega_rad_s": list(ref.omega_rad_s),
                      "phase_rad": list(ref.phase_rad), "offset": ref.offset},
        "meta": {"plant": model.name, "source": model.spec.source, "train_at": train_at,
                 "grid": grid, "samples_per_state": per_axis,
                 "fit_rms_error": float(np.sqrt(np.mean(err**2))),
                 "fit_max_error": float(np.max(np.abs(err))),
                 "g_range": [g_lo, g_hi], "input_sign": int(sign),
                 "g_region_ratio": gd.ratio, "g_fit_rms_error": gd.fit_rms,
                 "g_fit_max_relative_error": gd.fit_max_rel,
                 "units": signal_units([(s.name, s.unit) for s in spec.states],
                                       spec.input.name, spec.input.unit)},
    }
    tune(model, params, g_ratio_max(model, params), why)
    params["meta"]["rules"] = why
    return Trained(params, params["meta"]["fit_rms_error"], params["meta"]["fit_max_error"],
                   float(np.max(np.abs(y))))


def g_ratio_max(model: PlantModel, params: dict[str, Any], draws: int = 16) -> float:
    """The largest true g (sign-corrected) over the smallest estimate the law can form at the
    same state, over the training samples and parameter draws (verdict.discrete_margin)."""
    x = training_samples(model)
    xs = [x[:, i] for i in range(model.order)]
    sign = float(params["actuator"].get("input_sign", 1))
    low = smallest_estimate(params["g"], float(params["g_m"]), x)
    return max(float(np.max(sign * np.broadcast_to(np.asarray(model.g(xs, p), dtype=float),
                                                   (len(x),)) / low))
               for p in _parameter_draws(model, draws))


def scenario_text(model: PlantModel, params_name: str, folder: Path | None = None,
                  plant_file: Path | None = None) -> str:
    """A scenario for the designed controller: the nominal plant, starting on the reference.
    It names plant_file (default: the model's own file) relative to folder, the scenario's
    own folder, which is what the scenario loader resolves a relative plant.file against;
    without folder, absolutely. A plant_file is a copy kept with the design, and the scenario
    says so."""
    d, _ = resolve(model)
    assert d.reference is not None
    from host_sim.sil.reference_signal import MultiSine
    ref = MultiSine(tuple(d.reference.amplitude), tuple(d.reference.omega_rad_s),
                    tuple(d.reference.phase_rad), d.reference.offset)
    x0 = ref.derivatives(0.0, model.order)[:model.order]
    values = ", ".join(f"{k} = {v!r}" for k, v in model.nominal().items())
    named = (plant_file or model.path).resolve()
    plant_ref = (os.path.relpath(named, folder.resolve()) if folder is not None
                 else str(named))
    copy_note = ("" if plant_file is None else
                 f"# plant.file is a copy of {model.path.name}, kept with the design; a "
                 "relative plant.file is\n# relative to this file's folder, so the folder "
                 "can be copied or moved whole.\n")
    return (f'# Written by host_sim design for {model.name}; the nominal plant of '
            f'{model.path.name}.\n{copy_note}name = "{model.name}"\n'
            f'duration_s = {d.duration_s!r}\n'
            f'transient_s = {d.transient_s!r}\nparams = "{params_name}"\n\n[plant]\n'
            f'model = "file"\nfile = "{plant_ref}"\nparameters = {{ {values} }}\n'
            f'x0 = {json.dumps(x0)}\n\n[reference]\namplitude = {list(d.reference.amplitude)}\n'
            f'omega_rad_s = {list(d.reference.omega_rad_s)}\n'
            f'phase_rad = {list(d.reference.phase_rad)}\noffset = {d.reference.offset!r}\n\n'
            '[[cases]]\nname = "design"\ntitle = "Adaptation and switching, nominal plant"\n')


def keep_plant_file(model: PlantModel, out: Path) -> Path:
    """The plant file copied into the design folder as NAME_plant.toml (nothing to copy when
    it is that file already), so that the folder holds everything its scenario names."""
    dest = out / f"{model.name}_plant.toml"
    src = model.path.resolve()
    if dest.exists() and os.path.samefile(src, dest):
        return dest
    write_text_atomic(dest, src.read_text(encoding="utf-8"))
    return dest


def design(model: PlantModel, out: Path, progress: bool = True) -> dict[str, Any]:
    """Train, check, write PARAMS.json and a scenario, run SIL, report; returns the summary."""
    from host_sim.design.design_figures import fig_g
    from host_sim.design.linear_check import linear_check
    from host_sim.report import plots
    from host_sim.sil import scenario
    from host_sim.sil.native import SilController
    from host_sim.sil.runner import run_case

    def say(msg: str) -> None:
        if progress:
            print(msg, file=sys.stderr, flush=True)

    out = output_dir(out)
    say(f"design {model.name}: training (order {model.order})")
    tr = train(model)
    params_path = out / f"{model.name}_params.json"
    params_mod.save(tr.params, params_path)
    params_mod.load(params_path)  # the firmware's own loader accepts it
    regions = [s.region for s in model.spec.states]
    warnings = (gain_warnings(tr.params)  # printed by the command whatever -q says
                + bus_range_warnings(regions, [s.name for s in model.spec.states]))
    sc_path = out / f"{model.name}_scenario.toml"
    kept = keep_plant_file(model, out)
    write_text_atomic(sc_path, scenario_text(model, params_path.name, out, kept))
    sc = scenario.load(sc_path)
    say(f"design {model.name}: SIL run, {sc.duration_s:g} s")
    r = run_case(sc, sc.case("design"), SilController, params=tr.params, progress=progress)
    r.save(out)
    fig = plots.fig_single(r, out, names=plots.SignalNames(
        y=model.spec.states[0].name, y_unit=model.spec.states[0].unit, u=model.spec.input.name,
        u_unit=model.spec.input.unit, s_unit=model.spec.states[-1].unit))
    target = model.spec.target
    figs = run_figures(r, sc.transient_s)
    met = bool(figs.rms_e <= target.rms_e_max)
    unit = model.spec.states[0].unit
    g_ratio = g_ratio_max(model, tr.params)
    line = last_line(model.name, met, figs, target.rms_e_max, unit,
                     params_mod.actuator_range(tr.params))
    why = [] if met else causes(tr.params, figs, target.rms_e_max, g_ratio, unit)
    g_fig = fig_g(model, tr.params, _parameter_draws(model, 16), out)
    margin = discrete_margin(tr.params, g_ratio)
    lin = linear_check(model, tr.params, margin)
    warnings = warnings + lin.warnings
    summary = {"plant": model.name, "order": model.order, "target": target.text,
               "target_met": met, "line": line, "causes": why, "rms_e": figs.rms_e,
               "peak_abs_S_over_s_lim": figs.peak_s_ratio,
               "saturated_pct": figs.saturated_pct, "slew_limited_pct": figs.slew_limited_pct,
               "tv_u_per_s": figs.tv_u_per_s, "u_range": [figs.u_lo, figs.u_hi],
               "discrete_margin": margin, "layer_bound": layer_bound(tr.params),
               "operating_point": {"x": lin.x_op, "u": lin.u_op,
                                   "poles_1_per_s": lin.poles_text(),
                                   "fastest_pole_ts": lin.fastest_pole_ts,
                                   "lambda_ts": lin.lambda_ts, "exact": lin.exact},
               "fit_rms_error": tr.rms_error, "fit_max_error": tr.max_error,
               "f_scale": tr.f_scale, "warnings": warnings, "params": str(params_path),
               "scenario": str(sc_path), "figure_png": str(fig), "g_png": str(g_fig)}
    summary["plant_file"] = str(kept)
    summary["dbc"] = str(write_design_dbc(tr.params, out / f"{model.name}.dbc", regions))
    write_text_atomic(out / f"{model.name}_design.md",
                      report_markdown(model, tr.params, summary, fig.name, g_fig.name))
    write_text_atomic(out / f"{model.name}_design.json", json.dumps(summary, indent=1) + "\n")
    return summary
