"""Design checks of a controller file: warnings, not errors (the firmware accepts the file).

gain_warnings() flags the adaptation gains that let one period's Euler step of (10) move an
estimate across a large part of its Omega_delta = [a - delta, b + delta]. With gamma = 2000
on the paper's g, an abrupt disturbance slams theta_g from one edge of its band to the other
(94 clamps in one case). The step of estimate i is bounded by

    Ts * gamma_i * |S_Delta| * |regressor_i|,

taken at |S_Delta| = S_LIM - Phi (where the switching term is meant to hold S), Gaussian
regressors and the bias <= 1, and for g the factor (xi_g + C)_i u_c with |u_c| <= u_max and
|xi_gi + C_i| <= max(1, g_m / min |theta_gi| over Omega_delta) (from (20)-(21)).
"""
from __future__ import annotations

from typing import Any

from host_sim.sil.params import actuator_range

FRACTION = 0.1  # a step above this share of Omega_delta's width is flagged


def _gammas(net: dict[str, Any]) -> list[float]:
    g = net["gamma"]
    size = len(net["lower"])
    return [float(v) for v in g] if isinstance(g, list) else [float(g)] * size


def _bands(params: dict[str, Any]) -> list[tuple[str, int, float, float, float, float, str]]:
    """Per estimate: (network, index, gamma, Omega_delta's lo and hi, the regressor factor
    of its step, the assumption in words)."""
    s_delta = float(params["s_lim"]) - float(params["phi"])
    u_max = max(abs(v) for v in actuator_range(params))  # the largest |u_c| the range lets by
    g_m = float(params["g_m"])
    out = []
    for name in ("f", "g"):
        net = params[name]
        delta = float(net["delta"])
        for i, (a, b, gamma) in enumerate(zip(net["lower"], net["upper"], _gammas(net))):
            lo, hi = float(a) - delta, float(b) + delta
            if name == "f":
                factor, what = 1.0, f"|S_Delta| = S_LIM - Phi = {s_delta:g}"
            else:
                factor = max(1.0, g_m / min(abs(lo), abs(hi))) * u_max
                what = (f"|S_Delta| = S_LIM - Phi = {s_delta:g} and |u_c| = u_max = "
                        f"{u_max:g}")
            out.append((name, i, gamma, lo, hi, factor, what))
    return out


def gamma_limits(params: dict[str, Any], fraction: float = FRACTION) -> dict[str, list[float]]:
    """Per network, each estimate's largest gamma whose one-period step stays within
    fraction of its Omega_delta (inf for a band of no width)."""
    ts = float(params["ts_s"])
    s_delta = float(params["s_lim"]) - float(params["phi"])
    out: dict[str, list[float]] = {"f": [], "g": []}
    for name, _, _, lo, hi, factor, _ in _bands(params):
        width = hi - lo
        out[name].append(fraction * width / (ts * s_delta * factor) if width > 0
                         else float("inf"))
    return out


def gain_warnings(params: dict[str, Any], fraction: float = FRACTION) -> list[str]:
    """One line per estimate whose worst one-period step exceeds fraction of its band."""
    ts = float(params["ts_s"])
    s_delta = float(params["s_lim"]) - float(params["phi"])
    out = []
    for name, i, gamma, lo, hi, factor, what in _bands(params):
        width = hi - lo
        step = ts * gamma * s_delta * factor
        if width > 0 and step > fraction * width:
            limit = fraction * width / (ts * s_delta * factor)
            out.append(
                f"{name}.gamma[{i}] = {gamma:g}: one period can move {name}.theta[{i}] by "
                f"{step:.3g}, {100 * step / width:.0f}% of its Omega_delta "
                f"[{lo:.4g}, {hi:.4g}] (at {what}); an abrupt disturbance will throw it "
                f"from edge to edge (clamps). gamma <= {limit:.3g} keeps the step under "
                f"{100 * fraction:.0f}%.")
    return out
