"""Disturbance d(t) added to x_n' (eq. (1)): bounded models and pulses.

d(t) = bias + sum_j A_j sin(w_j t + p_j) + noise_k + sum of active pulses,
where noise_k is uniform in [-noise, noise], drawn once per control period k from a seeded
generator (so runs are deterministic), and a pulse is a trapezoid: it ramps linearly from 0 to
its amplitude over rise_s from start_s, holds, and ramps back to 0 over rise_s before end_s
(rise_s = 0 gives a rectangle).
bound() is the bound of the continuous part, which assumption (A2) compares with D; pulses
are deliberately outside it.

Measurement noise is separate: measured(x) is the state the controller sees, x_j + v_j with
v_j uniform in [-measurement_noise_j, measurement_noise_j], drawn once per control period from
its own stream (numpy's default_rng([seed, 1])), so adding it leaves the d(t) stream as it was.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Pulse:
    """A trapezoidal disturbance pulse (rectangular when rise_s = 0)."""

    start_s: float
    end_s: float
    amplitude: float
    rise_s: float = 0.0

    def value(self, t: float) -> float:
        """The pulse's contribution at time t."""
        if not self.start_s <= t < self.end_s:
            return 0.0
        if self.rise_s <= 0.0:
            return self.amplitude
        ramp = min((t - self.start_s) / self.rise_s, (self.end_s - t) / self.rise_s, 1.0)
        return self.amplitude * ramp


@dataclass
class DisturbanceModel:
    """Deterministic disturbance with per-period noise; call begin_period(k) before each period."""

    bias: float = 0.0
    sine_amplitude: tuple[float, ...] = ()
    sine_omega_rad_s: tuple[float, ...] = ()
    sine_phase_rad: tuple[float, ...] = ()
    noise: float = 0.0
    seed: int = 0
    pulses: tuple[Pulse, ...] = ()
    measurement_noise: tuple[float, ...] = ()
    _noise_k: float = field(default=0.0, init=False)
    _rng: np.random.Generator = field(init=False, repr=False)
    _rng_measure: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (len(self.sine_amplitude) == len(self.sine_omega_rad_s) == len(self.sine_phase_rad)):
            raise ValueError("disturbance: sine_amplitude, sine_omega_rad_s and sine_phase_rad "
                             "must have the same length")
        if self.noise < 0.0:
            raise ValueError(f"disturbance: noise must be >= 0, got {self.noise}")
        for p in self.pulses:
            if not p.end_s > p.start_s:
                raise ValueError(f"disturbance: pulse {p} ends before it starts")
            if p.rise_s < 0.0 or 2.0 * p.rise_s > p.end_s - p.start_s:
                raise ValueError(f"disturbance: pulse {p}: rise_s must be in [0, (end_s - "
                                 "start_s) / 2]")
        if any(not (w >= 0.0 and math.isfinite(w)) for w in self.measurement_noise):
            raise ValueError("disturbance: measurement_noise must be finite and >= 0, got "
                             f"{list(self.measurement_noise)}")
        self._rng = np.random.default_rng(self.seed)
        self._rng_measure = np.random.default_rng([self.seed, 1])

    def bound(self) -> float:
        """Bound on |d| without the pulses (compare with D, assumption (A2))."""
        return abs(self.bias) + sum(abs(a) for a in self.sine_amplitude) + self.noise

    def begin_period(self, k: int) -> None:  # noqa: ARG002 - k documents the call site
        """Draw the noise held over control period k (calls must come in order)."""
        self._noise_k = float(self._rng.uniform(-self.noise, self.noise)) if self.noise > 0 else 0.0

    def measured(self, x: list[float]) -> list[float]:
        """The state the controller sees this period (call once per period, in order)."""
        if not self.measurement_noise:
            return x
        if len(self.measurement_noise) != len(x):
            raise ValueError(f"disturbance: measurement_noise has {len(self.measurement_noise)}"
                             f" values for a plant of order {len(x)}")
        w = np.asarray(self.measurement_noise)
        v = self._rng_measure.uniform(-w, w)
        return [x[j] + float(v[j]) for j in range(len(x))]

    def __call__(self, t: float) -> float:
        """d(t) within the current period."""
        d = self.bias + self._noise_k
        for a, w, p in zip(self.sine_amplitude, self.sine_omega_rad_s, self.sine_phase_rad):
            d += a * math.sin(w * t + p)
        for pulse in self.pulses:
            d += pulse.value(t)
        return d


def make_disturbance(spec: dict, extra_pulses: list[dict] | None = None) -> DisturbanceModel:
    """Build the disturbance from a scenario's [disturbance] table plus a case's pulses."""
    def vec(key: str) -> tuple[float, ...]:
        return tuple(float(v) for v in spec.get(key, []))

    pulses = []
    for p in list(spec.get("pulses", [])) + list(extra_pulses or []):
        try:
            pulses.append(Pulse(float(p["start_s"]), float(p["end_s"]), float(p["amplitude"]),
                                float(p.get("rise_s", 0.0))))
        except KeyError as exc:
            raise ValueError(f"disturbance pulse {p}: missing {exc} "
                             "(needs start_s, end_s, amplitude; rise_s is optional)") from None
    return DisturbanceModel(bias=float(spec.get("bias", 0.0)),
                            sine_amplitude=vec("sine_amplitude"),
                            sine_omega_rad_s=vec("sine_omega_rad_s"),
                            sine_phase_rad=vec("sine_phase_rad"),
                            noise=float(spec.get("noise", 0.0)), seed=int(spec.get("seed", 0)),
                            pulses=tuple(pulses),
                            measurement_noise=vec("measurement_noise"))
