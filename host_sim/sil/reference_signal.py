"""Reference trajectories y_d(t) with their derivatives y_d^(0..n)."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class MultiSine:
    """y_d(t) = offset + sum_j A_j sin(w_j t + p_j); smooth, with exact derivatives of any order."""

    amplitude: tuple[float, ...]
    omega_rad_s: tuple[float, ...]
    phase_rad: tuple[float, ...]
    offset: float = 0.0

    def __post_init__(self) -> None:
        if not (len(self.amplitude) == len(self.omega_rad_s) == len(self.phase_rad)):
            raise ValueError("reference: amplitude, omega_rad_s and phase_rad must have the "
                             "same length")

    def derivatives(self, t: float, order: int) -> list[float]:
        """[y_d, y_d', ..., y_d^(order)] at time t."""
        out = []
        for k in range(order + 1):
            acc = self.offset if k == 0 else 0.0
            for a, w, p in zip(self.amplitude, self.omega_rad_s, self.phase_rad):
                acc += a * w**k * math.sin(w * t + p + k * 0.5 * math.pi)
            out.append(acc)
        return out


def make_reference(spec: dict) -> MultiSine:
    """Build the reference from a scenario's [reference] table."""
    def vec(key: str, default: list[float]) -> tuple[float, ...]:
        v = spec.get(key, default)
        return tuple(float(x) for x in (v if isinstance(v, list) else [v]))

    amp = vec("amplitude", [0.0])
    return MultiSine(amplitude=amp, omega_rad_s=vec("omega_rad_s", [1.0] * len(amp)),
                     phase_rad=vec("phase_rad", [0.0] * len(amp)),
                     offset=float(spec.get("offset", 0.0)))
