"""Training of the f network by least squares, and the parameter boxes, for PARAMS.json.

The paper (Section 4) trains an RBF network with 8 Gaussian neurons on data from a wrong
initial model (34) and takes the parameter bounds "from the initial training". This tool:

1. samples the initial model's f on a grid over the training domain (Fig. 1),
2. places the centres on a grid (or by k-means on the samples) with widths from the spacing,
3. fits the weights (H Gaussians + bias) by ridge-regularised least squares (Fig. 2),
4. derives the box of each weight from a priori ranges of the physical parameters: the
   weights are linear in the data, and f is multilinear in (b, k0, k1, 1/m), so refitting at
   every corner of the ranges gives each weight's exact extremes; the box is those extremes
   widened by a margin of their span (a weight no corner moves, like the bias of the paper's
   f, which has no constant term, is widened by the median span instead of getting a box of
   zero width),
5. does the same for g = k/m (a bias-only network, as in the paper), keeping the box's
   Omega_delta away from zero (A7),
6. writes PARAMS.json with the controller settings from the training file.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from host_sim.plant.dynamics import MassSpringDamper
from host_sim.schemas import common as schema
from host_sim.schemas import training as training_schema
from host_sim.sil import params as params_mod
from host_sim.support import files

PHYS = ("m", "b", "k0", "k1", "k")


@dataclass
class TrainingResult:
    """What training produced: the parameters and the data behind Figs. 1-2."""

    params: dict[str, Any]
    grid_axes: list[np.ndarray]
    f_train: np.ndarray     # initial model's f on the grid (shape of the grid)
    f_fit: np.ndarray       # the trained network on the grid
    rms_error: float
    max_error: float


def grid_centres(domain: np.ndarray, counts: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Centres at the cell midpoints of a grid over the domain, widths = the cell size."""
    axes, spacing = [], []
    for (lo, hi), c in zip(domain, counts):
        step = (hi - lo) / c
        axes.append(lo + (np.arange(c) + 0.5) * step)
        spacing.append(step)
    centres = np.array(list(itertools.product(*axes)), dtype=float)
    widths = np.tile(np.array(spacing, dtype=float), (len(centres), 1))
    return centres, widths


def kmeans_centres(samples: np.ndarray, k: int, seed: int,
                   iterations: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Centres by Lloyd's k-means on the samples; width per axis = RMS spread of the cluster."""
    rng = np.random.default_rng(seed)
    centres = samples[rng.choice(len(samples), size=k, replace=False)].copy()
    labels = np.zeros(len(samples), dtype=int)
    for _ in range(iterations):
        dist = ((samples[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        labels = dist.argmin(axis=1)
        new = np.array([samples[labels == j].mean(axis=0) if np.any(labels == j) else centres[j]
                        for j in range(k)])
        if np.allclose(new, centres):
            break
        centres = new
    widths = np.array([np.sqrt(((samples[labels == j] - centres[j]) ** 2).mean(axis=0)) * 2.0
                       if np.sum(labels == j) > 1 else np.ptp(samples, axis=0) / k
                       for j in range(k)])
    return centres, np.maximum(widths, 1e-6)


def regressor_matrix(x: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Rows xi(x)^T = (R_1 .. R_H, 1) for each sample, eqs. (3)-(5) (Gaussian, per-axis width)."""
    z = (x[:, None, :] - centres[None, :, :]) / widths[None, :, :]
    gauss = np.exp(-(z**2).sum(axis=2))
    return np.hstack([gauss, np.ones((len(x), 1))])


def weight_boxes(lo: np.ndarray, hi: np.ndarray, margin: float,
                 fallback_span: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Boxes (A4) from each weight's extremes over the parameter ranges, widened by margin of
    their span. A weight that the ranges move by less than a thousandth of the most moved one
    (the paper's f bias: f of (33) has no constant term) would get a box of (almost) zero
    width and live in the projection band for good; it gets a box of the median span of the
    others (fallback_span if none moves), centred on its value, instead."""
    span = hi - lo
    fixed = span <= 1e-3 * max(float(np.max(span)), 1e-12)
    median_span = float(np.median(span[~fixed])) if np.any(~fixed) else fallback_span
    lo = np.where(fixed, lo - 0.5 * median_span, lo)
    hi = np.where(fixed, hi + 0.5 * median_span, hi)
    span = hi - lo
    return lo - margin * span, hi + margin * span


def fit_weights(phi: np.ndarray, y: np.ndarray, ridge: float) -> np.ndarray:
    """Ridge least squares: argmin |phi w - y|^2 + ridge |w|^2."""
    a = phi.T @ phi + ridge * np.eye(phi.shape[1])
    return np.linalg.solve(a, phi.T @ y)


def _msd(values: dict[str, float]) -> MassSpringDamper:
    return MassSpringDamper(m=values["m"], b=values["b"], k0=values["k0"], k1=values["k1"],
                            k=values.get("k", 1.0))


def train(config: dict[str, Any], source: str | Path = "training file") -> TrainingResult:
    """Train from a parsed training file (see host_sim/scenarios/paper_train.toml).

    config is checked against the training schema first; ValueError names source, the
    table and the key of each problem."""
    config = training_schema.as_dict(schema.validate(training_schema.TrainingFile, config, source))
    model_cfg = config["model"]
    ranges = config["ranges"]
    net = config["network"]
    ctl = config["controller"]
    init_vals = {k: float(model_cfg[k]) for k in PHYS}
    rng_vals: dict[str, tuple[float, float]] = {}
    for k in PHYS:
        lo, hi = (float(v) for v in ranges.get(k, [init_vals[k], init_vals[k]]))
        if not lo <= init_vals[k] <= hi:
            raise ValueError(f"{source}: ranges.{k} = [{lo}, {hi}] does not contain the "
                             f"initial model's {k} = {init_vals[k]}")
        rng_vals[k] = (lo, hi)

    domain = np.array(net["domain"], dtype=float)
    samples_n = [int(v) for v in net["samples"]]
    axes = [np.linspace(lo, hi, s) for (lo, hi), s in zip(domain, samples_n)]
    mesh = np.meshgrid(*axes, indexing="ij")
    x = np.stack([m.ravel() for m in mesh], axis=1)

    placement = net["centres"]
    if placement == "grid":
        centres, widths = grid_centres(domain, [int(v) for v in net["grid"]])
    else:
        centres, widths = kmeans_centres(x, int(net["n_neurons"]), int(net["seed"]))
    widths = widths * float(net["width_factor"])
    ridge = float(net["ridge"])
    phi = regressor_matrix(x, centres, widths)

    def fit(vals: dict[str, float]) -> np.ndarray:
        return fit_weights(phi, _msd(vals).f(x.T), ridge)

    theta_f0 = fit(init_vals)
    f_train = _msd(init_vals).f(x.T)
    f_fit = phi @ theta_f0
    corners = [fit(dict(zip(PHYS, combo)))
               for combo in itertools.product(*(rng_vals[k] for k in PHYS))]
    corners_arr = np.array(corners)
    margin = float(net["box_margin"])
    lower_f, upper_f = weight_boxes(corners_arr.min(axis=0), corners_arr.max(axis=0), margin)
    delta_fraction = float(net["delta_fraction"])
    delta_f = delta_fraction * float(np.median(upper_f - lower_f))

    g_lo = rng_vals["k"][0] / rng_vals["m"][1]
    g_hi = rng_vals["k"][1] / rng_vals["m"][0]
    g0 = init_vals["k"] / init_vals["m"]
    lower_g = g_lo * (1.0 - margin)
    upper_g = g_hi * (1.0 + margin)
    delta_g = min(delta_fraction * (upper_g - lower_g), 0.5 * lower_g)

    gam_f = ctl["gamma_f"]
    gam_g = ctl["gamma_g"]
    actuator = dict(ctl["actuator"])
    params: dict[str, Any] = {
        "format": params_mod.FORMAT,
        "comment": "Generated by 'python -m host_sim train'; edit the training file, not this.",
        "order": 2,
    }
    for key in ("ts_s", "lambda", "k_s", "phi", "s_lim", "g_m", "d", "d_f", "d_g"):
        params[key] = float(ctl[key])
    params["adapt"] = bool(ctl["adapt"])
    params["switching"] = bool(ctl["switching"])
    params["switching_mode"] = str(ctl["switching_mode"])
    params["u_safe"] = float(ctl["u_safe"])
    params["actuator"] = actuator
    ref = config["reference"]
    params["reference"] = {k: ref[k] for k in ("amplitude", "omega_rad_s", "phase_rad", "offset")}
    params["f"] = {
        "centres": centres.round(9).tolist(),
        "sigma": widths.round(9).tolist(),
        "theta0": theta_f0.round(6).tolist(),
        "lower": lower_f.round(6).tolist(),
        "upper": upper_f.round(6).tolist(),
        "gamma": gam_f if isinstance(gam_f, list) else float(gam_f),
        "delta": round(delta_f, 6),
    }
    params["g"] = {
        "centres": [], "sigma": [], "theta0": [round(g0, 9)],
        "lower": [round(lower_g, 9)], "upper": [round(upper_g, 9)],
        "gamma": gam_g if isinstance(gam_g, list) else float(gam_g),
        "delta": round(delta_g, 9),
    }
    err = f_fit - f_train
    params["meta"] = {
        "initial_model": init_vals, "ranges": {k: list(v) for k, v in rng_vals.items()},
        "domain": domain.tolist(), "centres": placement,
        "fit_rms_error": float(np.sqrt(np.mean(err**2))), "fit_max_error": float(np.abs(err).max()),
        "max_s_delta_without_clamp_f": delta_f / (params["ts_s"] * float(np.max(gam_f))),
    }
    shape = tuple(samples_n)
    f_train = np.asarray(f_train)
    return TrainingResult(params=params, grid_axes=axes, f_train=f_train.reshape(shape),
                          f_fit=f_fit.reshape(shape), rms_error=params["meta"]["fit_rms_error"],
                          max_error=params["meta"]["fit_max_error"])


def load_training_file(path: str | Path) -> dict[str, Any]:
    """Parse a training TOML file (a bounded regular file, nested as a person writes it) with
    a message naming the file on errors."""
    return files.load_toml(path, "training file")
