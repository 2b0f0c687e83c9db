"""The design report's figure of g: the true input gain over the operating region next to the
controller's estimate g_hat = xi_g(x)^T theta_g, its start value and the band Omega_delta
lets it take."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from host_sim.design.training import regressor_matrix
from host_sim.plant.plantfile import PlantModel
from host_sim.report.plots import plt  # plt with the Agg backend set
from host_sim.support.atomic import savefig_atomic

POINTS = 121


def g_axis(model: PlantModel) -> int:
    """The state g varies most along at nominal parameters, the others at their region's
    centre (0 when g does not depend on the state)."""
    states = model.spec.states
    centre = [0.5 * (s.region[0] + s.region[1]) for s in states]
    spread = []
    for i, s in enumerate(states):
        xs = [np.full(POINTS, c) for c in centre]
        xs[i] = np.linspace(s.region[0], s.region[1], POINTS)
        g = np.asarray(model.g(xs, model.nominal()), dtype=float) + np.zeros(POINTS)
        spread.append(float(np.ptp(g)))
    return int(np.argmax(spread)) if max(spread) > 0 else 0


def g_hat_band(params: dict[str, Any], x: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                 np.ndarray]:
    """g_hat at theta0, and its smallest and largest value over Omega_delta, at states x (the
    regressors are >= 0, so the extremes take every weight at an edge of its band)."""
    g = params["g"]
    n = x.shape[1]
    centres = np.asarray(g["centres"], dtype=float).reshape(-1, n)
    sigma = np.asarray(g["sigma"], dtype=float).reshape(-1, n)
    xi = regressor_matrix(x, centres, sigma)
    delta = float(g["delta"])
    lo = np.asarray(g["lower"], dtype=float) - delta
    hi = np.asarray(g["upper"], dtype=float) + delta
    return xi @ np.asarray(g["theta0"], dtype=float), xi @ lo, xi @ hi


def fig_g(model: PlantModel, params: dict[str, Any], draws: list[dict[str, float]],
          out: Path) -> Path:
    """g and g_hat along the state g depends on (the others at their region's centre)."""
    axis = g_axis(model)
    states = model.spec.states
    x = np.tile([0.5 * (s.region[0] + s.region[1]) for s in states], (POINTS, 1))
    x[:, axis] = np.linspace(states[axis].region[0], states[axis].region[1], POINTS)
    xs = [x[:, i] for i in range(model.order)]

    sign = float(params["actuator"].get("input_sign", 1))

    def g_at(p: dict[str, float]) -> np.ndarray:  # the gain the law sees: sign * g
        return sign * np.broadcast_to(np.asarray(model.g(xs, p), dtype=float), (POINTS,))

    g_name = "g" if sign > 0 else "-g"
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, values in enumerate(draws):
        ax.plot(x[:, axis], g_at(values), color="0.75", lw=0.6,
                label=f"true {g_name}, parameter draws" if i == 0 else None)
    ax.plot(x[:, axis], g_at(model.nominal()), color="k", lw=1.4, label=f"true {g_name}, nominal")
    g0, lo, hi = g_hat_band(params, x)
    ax.fill_between(x[:, axis], lo, hi, color="tab:blue", alpha=0.15,
                    label="g_hat over Omega_delta")
    ax.plot(x[:, axis], g0, color="tab:blue", lw=1.4, ls="--", label="g_hat at theta0")
    ax.axhline(float(params["g_m"]), color="r", ls=":", lw=0.9, label="g_m")
    unit_u = model.spec.input.unit or "unit of u"
    unit_x = states[-1].unit or "unit of x_n"
    ax.set_xlabel(f"{states[axis].name} [{states[axis].unit or '-'}]")
    ax.set_ylabel(f"{g_name} [({unit_x})/s per {unit_u}]")
    ax.set_title(f"{model.name}: input gain {g_name} and its estimate over the region"
                 + ("" if sign > 0 else " (input_sign = -1)"))
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    p = out / "g_estimate.png"
    savefig_atomic(fig, p, dpi=100)
    plt.close(fig)
    return p
