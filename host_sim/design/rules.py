"""Design rules: what `host_sim design` chooses where the plant file does not say (every value
of [design] overrides its rule; a plant file needs no [design] table at all).

Before training (resolve):

- actuator: u_min, u_max from [design], else the plant file's input.range; slew_per_s from
  [design], else input.slew_per_s, else the whole range in SLEW_PERIODS periods (no slew
  limit to speak of);
- Ts = 1 ms, lambda = 10 1/s (the paper's);
- S_LIM = e_target lambda^(n-1) (n >= 2), e_target (n = 1): inside |S| <= S_LIM the error
  obeys S = (d/dt + lambda)^(n-1) e, so it settles within S_LIM / lambda^(n-1) (Slotine and
  Li, Applied Nonlinear Control, 1991, section 7.1), which the rule makes the target itself;
- Phi = S_LIM / 10 (the paper's ratio, 0.01 against 0.1);
- the reference: a sine about the centre of x1's region, of a quarter of its width, at the
  frequency that asks REF_AUTHORITY of the actuator's authority for the n-th derivative,
  A w^n = REF_AUTHORITY g_lo (u_max - u_min) / 2 with g_lo the smallest |g| over the region,
  at most 1 rad/s; duration 10 s, transient 2 s.

After the networks and boxes (tune):

- K_S = min(20, MARGIN / (Ts max g/g_hat_min)): the continuous term's reaching step per
  sample, S(k+1) = (1 - Ts K_S g/g_hat) S(k), stays monotone (host_sim.design.verdict);
- each gamma = min(2000, the gain check's bound): one period's Euler step of (17) moves an
  estimate by at most a tenth of its Omega_delta (host_sim.design.gain_check).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from host_sim.plant.plantfile import PlantModel
from host_sim.schemas.plant import Design

SLEW_PERIODS = 10     # the default slew: the whole range in this many periods
REF_AUTHORITY = 0.1   # the default reference's n-th derivative, as a share of the authority
MARGIN = 0.9          # Ts K_S max g / g_hat_min kept below this
K_S, GAMMA = 20.0, 2000.0  # the paper's values, the rules' upper ends


def _given(model: PlantModel) -> dict[str, Any]:
    """The [design] values the plant file states (by their TOML names)."""
    d = model.spec.design
    if d is None:
        return {}
    return d.model_dump(by_alias=True, include=d.model_fields_set, exclude_none=True)


def smallest_gain(model: PlantModel) -> float:
    """min |g| over the corners and centres of the region and of the parameter ranges."""
    return min(abs(float(model.g(xs, p))) for xs, p in model.corners())


def default_reference(model: PlantModel, u_min: float, u_max: float) -> dict[str, Any]:
    """The reference rule: a quarter of x1's region about its centre, at the frequency that
    asks REF_AUTHORITY of the actuator's authority, at most 1 rad/s."""
    lo, hi = model.spec.states[0].region
    amplitude = 0.25 * (hi - lo)
    authority = smallest_gain(model) * 0.5 * (u_max - u_min)
    omega = min(1.0, (REF_AUTHORITY * authority / amplitude) ** (1.0 / model.order))
    return {"amplitude": [float(f"{amplitude:.6g}")], "omega_rad_s": [float(f"{omega:.6g}")],
            "phase_rad": [0.0], "offset": float(f"{0.5 * (lo + hi):.6g}")}


def resolve(model: PlantModel) -> tuple[Design, dict[str, str]]:
    """A complete [design] for model: its own values, the rules for the rest; and, for each
    value a rule chose, the rule in words (for the report)."""
    given = _given(model)
    why: dict[str, str] = {}
    inp = model.spec.input

    def rule(key: str, value: Any, text: str) -> None:
        if key not in given:
            given[key] = value
            why[key] = text

    if "u_max" not in given and inp.range is None:
        raise ValueError(f"{model.path}: the actuator's range is not given: write input = "
                         "{ ..., range = [u_min, u_max] } (or [design] u_max)")
    if inp.range is not None:
        rule("u_min", float(inp.range[0]), "input.range")
        rule("u_max", float(inp.range[1]), "input.range")
    u_max = float(given["u_max"])
    u_min = float(given.get("u_min", -u_max))
    rule("ts_s", 0.001, "1 ms")
    ts = float(given["ts_s"])
    if inp.slew_per_s is not None:
        rule("slew_per_s", inp.slew_per_s, "input.slew_per_s")
    rule("slew_per_s", float(f"{(u_max - u_min) / (SLEW_PERIODS * ts):.6g}"),
         f"the whole range in {SLEW_PERIODS} periods")
    rule("lambda", 10.0, "the paper's 10 1/s")
    n, lam, target = model.order, float(given["lambda"]), model.spec.target.rms_e_max
    s_lim = target * lam ** (n - 1) if n > 1 else target
    rule("s_lim", float(f"{s_lim:.6g}"), "e_target lambda^(n-1): the layer's error bound is "
                                         "the target")
    rule("phi", float(f"{float(given['s_lim']) / 10.0:.6g}"), "S_LIM / 10")
    if "reference" not in given:
        given["reference"] = default_reference(model, u_min, u_max)
        why["reference"] = (f"a quarter of {model.spec.states[0].name}'s region about its "
                            f"centre, n-th derivative {REF_AUTHORITY:g} of the authority")
    return Design.model_validate(given), why


def tune(model: PlantModel, params: dict[str, Any], g_ratio: float,
         why: dict[str, str]) -> None:
    """The rules that need the networks: K_S from the discrete margin, the gammas from the
    gain check's bound, where the plant file does not give them (params changed in place)."""
    from host_sim.design.gain_check import gamma_limits
    given = _given(model)
    ts = float(params["ts_s"])
    if "k_s" not in given:
        params["k_s"] = float(f"{min(K_S, MARGIN / (ts * g_ratio)):.6g}")
        why["k_s"] = f"min(20, {MARGIN:g} / (Ts max g/g_hat_min)), max g/g_hat_min = " \
                     f"{g_ratio:.4g}"
    limits = gamma_limits(params)
    for net in ("f", "g"):
        if f"gamma_{net}" not in given:
            bound = float(np.min(limits[net])) if len(limits[net]) else math.inf
            params[net]["gamma"] = float(f"{min(GAMMA, 0.99 * bound):.6g}")
            why[f"gamma_{net}"] = f"min(2000, the gain check's bound {bound:.4g})"
