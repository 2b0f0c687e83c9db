"""The g network of a design (step 3 of host_sim.design.designer).

Where g (the gain the law sees, input_sign g > 0) varies over the operating region by at most
G_RATIO at the training values, one estimate will do: a bias-only network, as in the paper's
example, whose box is g's range over the region and the parameter ranges. Where it varies
more, one constant cannot follow it (a levitated ball's 1/x^2 gain varies 25x over 4 to 20
mm) and the network gets neurons on a grid along the states g depends on (g_grid):

- the weights are fitted by non-negative least squares (scipy.optimize.nnls) and kept at
  least FLOOR_SHARE g_lo / (H + 1): the regressors are >= 0, so positive weights keep every
  g_hat > 0, and every weight's box keeps one sign, which (A7) and the firmware's
  validate_g_sign need;
- each box is the weight's extremes over the parameter draws (every corner of the ranges and
  random points inside), widened as the f boxes are (training.weight_boxes), its lower edge
  kept at the floor; delta keeps Omega_delta off zero (at most half the smallest lower edge);
- g_m is half the smallest g over (H + 1): the law floors each term theta_gi xi_gi at g_m
  (law.c, control_denominator), so g_hat is never below (H + 1) g_m, which must stay under
  the smallest true g.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import nnls

from host_sim.design.training import grid_centres, regressor_matrix, weight_boxes

G_RATIO = 1.5        # g varying more than this over the region gets neurons
WIDE = 4.0           # width, in regions, of the g neurons along a state g does not depend on
FLOOR_SHARE = 0.02   # each weight stays at least this share of g_lo / (H + 1)


@dataclass
class GDesign:
    """What the design of the g network produced."""

    net: dict[str, Any]       # PARAMS.json's "g" (without gamma)
    g_m: float                # the lower bound the law uses
    ratio: float              # max g / min g over the region at the training values
    fit_rms: float            # RMS of g_hat(theta0) - g over the training samples
    fit_max_rel: float        # largest |g_hat - g| / g there


def region_ratio(g_train: np.ndarray) -> float:
    """max g / min g over the training samples (g > 0)."""
    return float(np.max(g_train) / np.min(g_train))


def _nonnegative_fit(phi: np.ndarray, g: np.ndarray, floor: float) -> np.ndarray:
    w, _ = nnls(phi, g, maxiter=50 * phi.shape[1])
    return np.maximum(w, floor)


def g_grid(depends: Sequence[bool]) -> list[int]:
    """Neurons per state for the g network: along the states g depends on only (16 for one,
    4 x 4 for two, 2 per state for three or four: at most 16, CTL_MAX_NEURONS), one
    elsewhere."""
    per = {1: 16, 2: 4}.get(sum(depends), 2)
    return [per if dep else 1 for dep in depends]


def g_regressors(x: np.ndarray, domain: np.ndarray, depends: Sequence[bool],
                 width_factor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centres, widths, regressor matrix) of the g network on the grid of g_grid(): the
    widths of the f network's rule (cell size times width_factor) along the states g depends
    on, WIDE times the region elsewhere, so that xi_g barely varies there."""
    centres, widths = grid_centres(domain, g_grid(depends))
    for i, dep in enumerate(depends):
        widths[:, i] *= width_factor if dep else WIDE
    return centres, widths, regressor_matrix(x, centres, widths)


def design_g(x: np.ndarray, domain: np.ndarray, depends: Sequence[bool], width_factor: float,
             g_at: Callable[[dict[str, float]], np.ndarray], train_at: dict[str, float],
             draws: Sequence[dict[str, float]], margin: float, delta_fraction: float,
             g_m: float | None) -> GDesign:
    """The g network from g_at(parameters) -> g (sign-corrected) at the training samples x
    (states over domain; depends: which states g depends on)."""
    g_train = g_at(train_at)
    every = np.concatenate([g_at(p) for p in draws])
    g_lo, g_hi = float(every.min()), float(every.max())
    ratio = region_ratio(g_train)
    if ratio <= G_RATIO:
        g0 = float(np.mean(g_train))
        lower, upper = g_lo * (1.0 - margin), g_hi * (1.0 + margin)
        delta = min(delta_fraction * (upper - lower), 0.5 * lower)
        if delta <= 0.0:
            delta = 0.5 * lower
        theta0 = min(max(g0, g_lo), g_hi)
        err = theta0 - g_train
        return GDesign({"centres": [], "sigma": [], "theta0": [round(theta0, 9)],
                        "lower": [round(lower, 9)], "upper": [round(upper, 9)],
                        "delta": round(delta, 9)},
                       g_m if g_m is not None else 0.5 * g_lo, ratio,
                       float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err) / g_train)))
    centres, widths, phi = g_regressors(x, domain, depends, width_factor)
    size = phi.shape[1]
    floor = FLOOR_SHARE * g_lo / size
    w0 = _nonnegative_fit(phi, g_train, floor)
    weights = np.array([_nonnegative_fit(phi, g_at(p), floor) for p in draws] + [w0])
    lo_w, hi_w = weight_boxes(weights.min(axis=0), weights.max(axis=0), margin,
                              fallback_span=g_hi)
    lo_w = np.maximum(lo_w, floor)
    hi_w = np.maximum(hi_w, lo_w)
    w0 = np.clip(w0, lo_w, hi_w)
    delta = min(delta_fraction * float(np.median(hi_w - lo_w)), 0.5 * float(lo_w.min()))
    err = phi @ w0 - g_train
    return GDesign({"centres": centres.round(9).tolist(), "sigma": widths.round(9).tolist(),
                    "theta0": w0.round(9).tolist(), "lower": lo_w.round(9).tolist(),
                    "upper": hi_w.round(9).tolist(), "delta": round(delta, 9)},
                   g_m if g_m is not None else 0.5 * g_lo / size, ratio,
                   float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err) / g_train)))


def smallest_estimate(net: dict[str, Any], g_m: float, x: np.ndarray) -> np.ndarray:
    """The smallest g_hat the law can form at states x: every weight at its Omega_delta's
    lower edge, each term floored at g_m as control_denominator (law.c) floors it."""
    n = x.shape[1]
    centres = np.asarray(net["centres"], dtype=float).reshape(-1, n)
    sigma = np.asarray(net["sigma"], dtype=float).reshape(-1, n)
    xi = regressor_matrix(x, centres, sigma)
    low = np.asarray(net["lower"], dtype=float) - float(net["delta"])
    return np.sum(np.maximum(xi * low, g_m), axis=1)
