"""The linearised check: open-loop poles at the operating point, against the sample rate."""
from __future__ import annotations

import math

import pytest

from host_sim.design.designer import train
from host_sim.design.linear_check import linear_check
from host_sim.plant import plantfile


def test_the_levitated_balls_poles_are_the_textbooks() -> None:
    """x'' = g0 - (k/m) u / x^2 held at x* by u* = g0 m x*^2 / k: x'' ~ (2 g0 / x*) dx, so
    the poles are +-sqrt(2 g0 / x*), one unstable."""
    model = plantfile.find("maglev")
    c = linear_check(model, train(model).params, 0.5)
    x = 0.5 * (0.0035 + 0.02)
    assert c.x_op == [x, 0.0] and c.exact
    assert c.u_op == pytest.approx(9.81 * 0.02 * x**2 / 1.962e-5)
    pole = math.sqrt(2 * 9.81 / x)
    assert [p.real for p in c.poles] == pytest.approx([-pole, pole])
    assert c.warnings == []


def _plant(tmp_path, a: float, u_max: float = 50.0):
    (tmp_path / "fast.toml").write_text(f"""name = "fast"
source = "a test plant"
order = 1
input = {{ name = "u", unit = "V", range = [{-u_max}, {u_max}] }}
states = [{{ name = "y", unit = "m", region = [1.0, 3.0] }}]
[dynamics]
f = "-a*x1"
g = "b"
[parameters]
a = {{ nominal = {a}, range = [{a}, {a}] }}
b = {{ nominal = 1.0, range = [1.0, 1.0] }}
[target]
text = "RMS e <= 0.01"
rms_e_max = 0.01
""")
    return plantfile.load(tmp_path / "fast.toml")


def test_a_pole_near_the_sample_rate_and_an_unreachable_point_are_warned(tmp_path) -> None:
    model = _plant(tmp_path, a=500.0)
    params = train(model).params
    c = linear_check(model, params, 0.5)
    assert [p.real for p in c.poles] == pytest.approx([-500.0])
    assert any(w.startswith("the fastest open-loop pole, 500 1/s, is 0.5 of the sample rate")
               for w in c.warnings), c.warnings
    # holding y = 2 needs u = 500 * 2 = 1000, beyond a range of [-50, 50]
    assert any("needs u = 1000, outside [-50, 50]" in w for w in c.warnings), c.warnings
    assert any("discrete margin" in w for w in linear_check(model, params, 1.2).warnings)


def test_a_slow_pole_inside_the_range_is_not_warned(tmp_path) -> None:
    model = _plant(tmp_path, a=2.0)
    assert linear_check(model, train(model).params, 0.5).warnings == []


def test_coulomb_friction_is_no_pole() -> None:
    """dcmotor2's sign(x2) has no derivative at rest: the secant across it is reported as
    such and draws no pole warning."""
    model = plantfile.find("dcmotor2")
    c = linear_check(model, train(model).params, 0.5)
    assert not c.exact and c.warnings == []
