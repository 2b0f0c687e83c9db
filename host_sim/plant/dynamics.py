"""Phase-variable SISO plants, eq. (1), integrated with RK4 under a zero-order hold on u.

x1' = x2, ..., x_{n-1}' = x_n, x_n' = f(x) + g(x) u + d(t).

The integrator works on Python floats (not numpy arrays): for n <= 4 that is several times
faster per step than numpy's small-array overhead, which matters for 20,000-step runs.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

Disturbance = Callable[[float], float]


def _no_disturbance(_t: float) -> float:
    return 0.0


class PhaseVariablePlant:
    """A plant of order n in phase-variable form with callables f(x) and g(x).

    f and g take a sequence of n state values (floats, or numpy arrays of samples, when the
    functions are written with operators only) and return the drift and input gain.
    """

    def __init__(self, order: int, f: Callable[[Sequence[float]], float],
                 g: Callable[[Sequence[float]], float], name: str = "plant") -> None:
        if order < 1:
            raise ValueError(f"plant order must be >= 1, got {order}")
        self.order = order
        self.f = f
        self.g = g
        self.name = name

    def derivative(self, x: Sequence[float], u: float, d: float) -> list[float]:
        """State derivative x' for input u and disturbance d, eq. (1)."""
        dx = list(x[1:])
        dx.append(self.f(x) + self.g(x) * u + d)
        return dx

    def step(self, x: Sequence[float], u: float, t: float, period_s: float, substeps: int = 4,
             disturbance: Disturbance = _no_disturbance) -> list[float]:
        """Advance the state by one control period with u held (ZOH), RK4 in `substeps` steps.

        The disturbance is evaluated as a function of time inside the RK4 stages.
        """
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        h = period_s / substeps
        n = self.order
        xs = [float(v) for v in x]
        try:
            xs = self._rk4(xs, u, t, h, n, substeps, disturbance)
        except OverflowError:
            xs = [math.inf] * n
        if not all(math.isfinite(v) for v in xs):
            raise FloatingPointError(f"{self.name}: state became non-finite at t = {t:.6g} s "
                                     f"(from x = {list(x)}); the loop has diverged")
        return xs

    def _rk4(self, xs: list[float], u: float, t: float, h: float, n: int, substeps: int,
             disturbance: Disturbance) -> list[float]:
        for i in range(substeps):
            ti = t + i * h
            k1 = self.derivative(xs, u, disturbance(ti))
            x2 = [xs[j] + 0.5 * h * k1[j] for j in range(n)]
            dm = disturbance(ti + 0.5 * h)
            k2 = self.derivative(x2, u, dm)
            x3 = [xs[j] + 0.5 * h * k2[j] for j in range(n)]
            k3 = self.derivative(x3, u, dm)
            x4 = [xs[j] + h * k3[j] for j in range(n)]
            k4 = self.derivative(x4, u, disturbance(ti + h))
            xs = [xs[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) for j in range(n)]
        return xs


@dataclass(frozen=True)
class MassSpringDamper:
    """The paper's nonlinear mass-spring-damper, eqs. (32)-(33), damping x'|x'| as in (33).

    m x'' + b x'|x'| + k0 x + k1 x^3 = k u, so f(x) = -(b x'|x'| + k0 x + k1 x^3)/m, g = k/m.
    """

    m: float
    b: float
    k0: float
    k1: float
    k: float = 1.0

    def __post_init__(self) -> None:
        if not self.m > 0.0:
            raise ValueError(f"mass m must be > 0, got {self.m}")

    def f(self, x: Any) -> Any:
        """Drift f(x) of (33); works on floats and on numpy arrays of samples."""
        pos, vel = x[0], x[1]
        return -(self.b * vel * abs(vel) + self.k0 * pos + self.k1 * pos * pos * pos) / self.m

    def g(self, x: Sequence[float]) -> float:  # noqa: ARG002 - part of the plant interface
        """Input gain g = k/m of (33)."""
        return self.k / self.m

    def plant(self) -> PhaseVariablePlant:
        """This model as a second-order phase-variable plant."""
        return PhaseVariablePlant(2, self.f, self.g, name="mass-spring-damper")


@dataclass(frozen=True)
class LinearChain:
    """x^(n) = -sum_i a_i x_(i+1) + b u: a linear phase-variable plant of any order.

    Used to exercise the firmware at orders other than the paper's n = 2.
    """

    a: tuple[float, ...]
    b: float

    def f(self, x: Sequence[float]) -> float:
        """Drift -a^T x."""
        return -sum(ai * xi for ai, xi in zip(self.a, x))

    def g(self, x: Sequence[float]) -> float:  # noqa: ARG002
        """Input gain b."""
        return self.b

    def plant(self) -> PhaseVariablePlant:
        """This model as a phase-variable plant of order len(a)."""
        return PhaseVariablePlant(len(self.a), self.f, self.g, name="linear chain")
