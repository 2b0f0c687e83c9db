"""A campaign's file and its draws: what each run samples, and whether a draw is still a plant.

Each run draws its plant parameters (uniform in the plant file's ranges, widened by the
stress factor), its initial state, its disturbance scale and its noise stream from
numpy's SeedSequence([seed, run index]), so a run's result depends on the master seed and
its index only, never on the workers or the chunking (host_sim.campaign.engine runs them).
"""
from __future__ import annotations

import copy
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from host_sim.schemas import common as schema
from host_sim.schemas.campaign import CampaignFile
from host_sim.schemas.scenario import before_the_end
from host_sim.support import files


def load(path: str | Path) -> dict[str, Any]:
    """A campaign file, checked, with its paths made absolute (a plain, picklable dict).
    The scenario, its case, the plant file and the controller are loaded and checked
    against the campaign here (setup()), so a bad campaign fails before anything runs."""
    path = Path(path)
    data = files.load_toml(path, "campaign file")
    c = schema.validate(CampaignFile, data, path).model_dump()
    # realpath, not resolve(): a symbolic link loop is the read's error to report
    c["scenario"] = os.path.realpath(path.parent / c["scenario"])
    if c["params"] is not None:
        c["params"] = os.path.realpath(path.parent / c["params"])
    c["path"] = str(path)
    setup(c)
    return c


_SETUP_CACHE: dict[str, tuple[Any, Any, Any, dict[str, Any]]] = {}


def setup(c: dict[str, Any]) -> tuple[Any, Any, Any, dict[str, Any]]:
    """The scenario, its case, the plant file and the controller of a campaign (loaded once
    per process: a worker runs many chunks of one campaign, and sympy is slow to parse)."""
    key = json.dumps(c, sort_keys=True)
    if key not in _SETUP_CACHE:
        _SETUP_CACHE.clear()
        _SETUP_CACHE[key] = _load_setup(c)
    sc, case, model, params = _SETUP_CACHE[key]
    return copy.deepcopy(sc), copy.deepcopy(case), model, copy.deepcopy(params)


def _load_setup(c: dict[str, Any]) -> tuple[Any, Any, Any, dict[str, Any]]:
    from host_sim.plant import plantfile
    from host_sim.sil import params as params_mod
    from host_sim.sil import scenario
    where = c["path"]
    try:
        sc = scenario.load(c["scenario"])
    except ValueError as exc:
        raise ValueError("\n".join(f"{where}: scenario: {line}"
                                    for line in str(exc).splitlines())) from None
    if sc.plant.get("model") != "file":
        raise ValueError(f"{where}: the scenario's plant must be a plant file (model = "
                         "\"file\"): campaigns sample its parameter ranges")
    try:
        case = sc.case(c["case"])
    except ValueError as exc:
        raise ValueError(f"{where}: case: {exc}") from None
    if c["duration_s"] is not None:
        sc.duration_s = float(c["duration_s"])
    if c["transient_s"] is not None:
        sc.transient_s = float(c["transient_s"])
    try:
        before_the_end(sc.transient_s, sc.duration_s)
    except ValueError as exc:
        raise ValueError(f"{where}: transient_s: {sc.transient_s:g} s {exc}") from None
    model = plantfile.find(str(sc.plant["file"]))
    _check_sampling(c, model)
    noise = c["sampling"]["measurement_noise"]
    if noise is not None:
        sc.disturbance = {**sc.disturbance, "measurement_noise": [float(w) for w in noise]}
    if c["params"]:
        try:
            params = params_mod.load(c["params"])
        except ValueError as exc:
            raise ValueError("\n".join(f"{where}: params: {line}"
                                        for line in str(exc).splitlines())) from None
    else:
        params = sc.params(check=False)
    sc.check_run(params, duration_from=where if c["duration_s"] is not None else None)
    return sc, case, model, params


def _check_sampling(c: dict[str, Any], model: Any) -> None:
    """[sampling] against the plant file: one value per state, and each parameter's range,
    widened by the stress, still finite (ValueError naming the campaign file and the key)."""
    s, where, n = c["sampling"], c["path"], model.order
    if len(s["x0_spread"]) > n:
        raise ValueError(f"{where}: sampling.x0_spread: {len(s['x0_spread'])} values for the "
                         f"{n} states of {model.name}")
    noise = s["measurement_noise"]
    if noise is not None and len(noise) != n:
        raise ValueError(f"{where}: sampling.measurement_noise needs {n} values (one per "
                         f"state of {model.name}), got {len(noise)}")
    stress = float(s["stress"])
    for k, p in model.spec.parameters.items():
        lo, hi = p.range
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * stress  # as sample() draws
        if not math.isfinite((mid + half) - (mid - half)):
            raise ValueError(f"{where}: sampling.stress: {stress:g} widens the range of "
                             f"parameter '{k}' [{lo:g}, {hi:g}] of {model.path} beyond the "
                             "largest number")


def sample(c: dict[str, Any], model: Any, base_x0: list[float], index: int) -> dict[str, Any]:
    """Run index's draw: parameter values, initial state, disturbance scale, noise seed and
    reference scale (drawn in that order, so a new draw never changes the earlier ones)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(c["seed"]), int(index)]))
    s = c["sampling"]
    values = {}
    for k, p in model.spec.parameters.items():
        lo, hi = p.range
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * float(s["stress"])
        values[k] = float(rng.uniform(mid - half, mid + half)) if half > 0 else float(lo)
    spread = list(s["x0_spread"]) + [0.0] * (len(base_x0) - len(s["x0_spread"]))
    x0 = [float(v + rng.uniform(-w, w)) if w > 0 else float(v)
          for v, w in zip(base_x0, spread)]
    lo, hi = s["disturbance_scale"]
    scale = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    seed = int(rng.integers(0, 2**31 - 1)) if s["noise_seeds"] else None
    lo, hi = s["reference_scale"]
    ref_scale = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    return {"run": index, "values": values, "x0": x0, "scale": scale, "noise_seed": seed,
            "reference_scale": ref_scale}


def physical(model: Any, values: list[dict[str, float]]) -> list[str | None]:
    """For each draw of parameter values, None if the plant stays one the law can control, or
    why not: f or g not finite, or g zero or of the other sign than the nominal plant's, at a
    corner or centre of the operating region. A stress above 1 widens the ranges beyond what
    the plant file was checked for (a mass can reach zero), and such a draw is not a plant:
    it is counted and reported, not run."""
    import itertools

    from host_sim.sil.batch import parameter_rows, vector_fg
    runs = len(values)
    if runs == 0:
        return []
    f, g = vector_fg(model, parameter_rows(model, values), runs)
    g_nom = float(model.g([0.5 * (s.region[0] + s.region[1]) for s in model.spec.states],
                          model.nominal()))
    axes = [(s.region[0], s.region[1], 0.5 * (s.region[0] + s.region[1]))
            for s in model.spec.states]
    why: list[str | None] = [None] * runs
    with np.errstate(all="ignore"):
        for corner in itertools.product(*axes):
            xs = [np.full(runs, v) for v in corner]
            try:
                fv, gv = f(xs), g(xs)
            except (ValueError, ZeroDivisionError, OverflowError, TypeError) as exc:
                raise ValueError(f"{model.path}: f or g cannot be evaluated at x = "
                                 f"{list(corner)} for sampled parameters: {exc}") from None
            bad_f = ~np.isfinite(fv)
            bad_g = ~np.isfinite(gv) | (gv == 0.0) | (np.sign(gv) != math.copysign(1.0, g_nom))
            for i in np.flatnonzero(bad_f | bad_g):
                if why[i] is None:
                    what = (f"f = {fv[i]:g}" if bad_f[i] else f"g = {gv[i]:g}")
                    why[i] = f"{what} at x = {[float(v) for v in corner]}"
    return why
