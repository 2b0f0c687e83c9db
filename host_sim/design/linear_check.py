"""The linearised check of a design: the plant's open-loop poles at its operating point, the
law's rates against the sample rate, and warnings where they are out of range.

The operating point is the centre of x1's region at rest (x2..xn = 0) with the input that
holds it there, u* = -f(x*) / g(x*), at the nominal parameters. About it the plant is
x' = A x + b u with A the companion matrix whose last row is d(f + g u*)/dx (sympy's exact
derivatives for a plant of expressions, central differences for a Python class), and the
open-loop poles are A's eigenvalues. Warned:

- a pole faster than POLE_TS / Ts (|p| Ts > POLE_TS): the sampled law cannot follow it (not
  where the derivative is a secant across a kink: that is no pole);
- lambda Ts > LAMBDA_TS: the sliding surface's own pole too close to the sample rate (the
  error filter (14) is then a poor discretisation);
- the discrete margin Ts K_S max(g / g_hat_min) >= 1 (host_sim.design.verdict);
- u* outside [u_min, u_max]: the actuator cannot hold the operating point.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy

from host_sim.plant.plantfile import PlantModel
from host_sim.sil.params import actuator_range

POLE_TS = 0.2
LAMBDA_TS = 0.1
STEP = 1e-6  # central differences for a class plant: this share of each region's width
KINK = 0.01  # and where an expression has no derivative at the point: a secant this wide


@dataclass
class LinearCheck:
    """The linearised figures of a design, and its warnings."""

    x_op: list[float]
    u_op: float
    poles: list[complex]
    fastest_pole_ts: float        # max |p| Ts
    lambda_ts: float
    exact: bool                   # sympy's derivatives (else differences)
    warnings: list[str] = field(default_factory=list)

    def poles_text(self) -> str:
        """The poles as text, 1/s, 4 digits."""
        return ", ".join(f"{p.real:.4g}" if abs(p.imag) < 1e-12 * max(abs(p), 1.0)
                         else f"{p.real:.4g}{p.imag:+.4g}j" for p in self.poles)


def _row(model: PlantModel, x: list[float], u: float) -> tuple[np.ndarray, bool]:
    """d(f + g u)/dx_i at x, nominal parameters; and whether sympy's exact derivatives gave
    it (False: differences, for a class plant or where f or g is not differentiable there,
    such as Coulomb friction's sign(x2) at rest)."""
    p = model.nominal()
    if model.f_expr is not None and model.g_expr is not None:
        syms = {str(s): s for s in (model.f_expr + model.g_expr).free_symbols}
        subs = {syms[k]: v for k, v in p.items() if k in syms}
        subs.update({syms[f"x{i + 1}"]: x[i] for i in range(model.order) if f"x{i + 1}" in syms})
        total = model.f_expr + model.g_expr * u
        try:
            row = np.array([float(sympy.diff(total, syms[f"x{i + 1}"]).subs(subs))
                            if f"x{i + 1}" in syms else 0.0 for i in range(model.order)])
            if np.all(np.isfinite(row)):
                return row, True
        except (TypeError, ValueError):
            pass
    row = np.zeros(model.order)
    for i, s in enumerate(model.spec.states):
        h = (STEP if model.f_expr is None else KINK) * (s.region[1] - s.region[0])
        hi, lo = list(x), list(x)
        hi[i] += h
        lo[i] -= h
        row[i] = ((model.f(hi, p) + model.g(hi, p) * u) - (model.f(lo, p) + model.g(lo, p) * u)
                  ) / (2 * h)
    return row, False


def linear_check(model: PlantModel, params: dict[str, Any], margin: float) -> LinearCheck:
    """The check at the operating point; margin is the design's discrete margin."""
    n = model.order
    lo, hi = model.spec.states[0].region
    x = [0.5 * (lo + hi)] + [0.0] * (n - 1)
    p = model.nominal()
    u = -float(model.f(x, p)) / float(model.g(x, p))
    a = np.zeros((n, n))
    a[np.arange(n - 1), np.arange(1, n)] = 1.0
    a[n - 1], exact = _row(model, x, u)
    poles = sorted((complex(v) for v in np.linalg.eigvals(a)), key=lambda v: (v.real, v.imag))
    ts = float(params["ts_s"])
    fastest = max(abs(v) for v in poles) * ts
    lam_ts = float(params["lambda"]) * ts
    out = LinearCheck(x, u, poles, fastest, lam_ts, exact)
    if fastest > POLE_TS and exact:  # a secant across a kink is no pole
        out.warnings.append(f"the fastest open-loop pole, {fastest / ts:.4g} 1/s, is "
                            f"{fastest:.3g} of the sample rate (above {POLE_TS:g}): a "
                            "shorter ts_s")
    if lam_ts > LAMBDA_TS:
        out.warnings.append(f"lambda Ts = {lam_ts:.3g} > {LAMBDA_TS:g}: the surface's pole "
                            "is close to the sample rate; a smaller lambda or ts_s")
    if margin >= 1.0:
        out.warnings.append(f"the discrete margin Ts K_S max(g/g_hat_min) = {margin:.3g} >= 1:"
                            " the continuous term overshoots a sample; a smaller k_s")
    u_min, u_max = actuator_range(params)
    if not u_min <= u <= u_max:
        out.warnings.append(f"holding the operating point x = {x} needs u = {u:.4g}, outside "
                            f"[{u_min:g}, {u_max:g}]")
    return out
