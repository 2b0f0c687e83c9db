"""A plant that a test loads through the plant file's python = "module:Class" protocol."""
from __future__ import annotations

import numpy as np


class Pendulum:
    """x'' = -(g0/l) sin x1 - c x2 + u / (m l^2)."""

    def f(self, x, p):  # noqa: ANN001, ANN201 - the protocol's signature
        return -(p["g0"] / p["l"]) * np.sin(x[0]) - p["c"] * x[1]

    def g(self, x, p):  # noqa: ANN001, ANN201
        return 1.0 / (p["m"] * p["l"] ** 2) + 0.0 * x[0]
