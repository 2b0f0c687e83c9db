"""The plant integrator against scipy, the models, references and disturbances."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from host_sim.plant.disturbance import DisturbanceModel, Pulse, make_disturbance
from host_sim.plant.dynamics import LinearChain, MassSpringDamper, PhaseVariablePlant
from host_sim.plant.from_scenario import make_plant
from host_sim.sil.reference_signal import MultiSine, make_reference


def _rk4_run(plant: PhaseVariablePlant, x0, inputs, ts, substeps, dist):
    x = list(x0)
    out = [x]
    for k, u in enumerate(inputs):
        dist.begin_period(k)
        x = plant.step(x, u, k * ts, ts, substeps, dist)
        out.append(x)
    return np.array(out)


def test_rk4_matches_solve_ivp_with_zoh_input() -> None:
    """Piecewise-constant u, smooth disturbance: RK4 x4 per 1 ms agrees with an adaptive solver."""
    model = MassSpringDamper(m=0.1, b=0.5, k0=0.05, k1=5.0)
    plant = model.plant()
    dist = DisturbanceModel(bias=0.01, sine_amplitude=(0.2,), sine_omega_rad_s=(3.0,),
                            sine_phase_rad=(0.1,))
    ts, steps = 0.001, 3000
    rng = np.random.default_rng(3)
    inputs = rng.uniform(-2.0, 2.0, steps)
    x0 = [0.3, -0.2]
    ours = _rk4_run(plant, x0, inputs, ts, 4, dist)
    x = np.array(x0)
    ref = [x]
    for k, u in enumerate(inputs):
        sol = solve_ivp(lambda t, y, u=u: [y[1], model.f(y) + model.g(y) * u + dist(t)],
                        (k * ts, (k + 1) * ts), x, method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
        ref.append(x)
    ref = np.array(ref)
    assert np.max(np.abs(ours - ref)) < 1e-8  # 3 s, 3000 periods: RK4 global error ~ 2e-9


def test_rk4_converges_at_fourth_order() -> None:
    """Halving the sub-step cuts the error by about 16 (so the integrator is RK4, not Euler)."""
    model = MassSpringDamper(m=0.1, b=0.5, k0=0.05, k1=5.0)
    plant = model.plant()
    sol = solve_ivp(lambda t, y: [y[1], model.f(y) + model.g(y) * 1.0], (0, 0.05), [0.5, 0.0],
                    method="DOP853", rtol=1e-13, atol=1e-15)
    exact = sol.y[:, -1]
    errs = []
    for sub in (1, 2):
        x = plant.step([0.5, 0.0], 1.0, 0.0, 0.05, sub)
        errs.append(np.max(np.abs(np.array(x) - exact)))
    assert 10.0 < errs[0] / errs[1] < 24.0


def test_msd_matches_equation_33() -> None:
    """f = -(b x'|x'| + k0 x + k1 x^3)/m, g = k/m."""
    m = MassSpringDamper(m=0.1, b=0.5, k0=0.05, k1=5.0, k=2.0)
    x, v = 0.3, -0.4
    assert m.f([x, v]) == pytest.approx(-(0.5 * v * abs(v) + 0.05 * x + 5.0 * x**3) / 0.1)
    assert m.g([x, v]) == pytest.approx(20.0)
    arr = m.f(np.array([[x, 0.1], [v, 0.2]]))
    assert arr.shape == (2,)


def test_linear_chain_any_order() -> None:
    """A third-order chain integrates like its matrix exponential."""
    from scipy.linalg import expm
    chain = LinearChain(a=(1.0, 3.0, 3.0), b=1.0)
    plant = chain.plant()
    assert plant.order == 3
    x = [1.0, 0.0, 0.0]
    for k in range(100):
        x = plant.step(x, 0.0, k * 0.01, 0.01, 4)
    a_mat = np.array([[0, 1, 0], [0, 0, 1], [-1, -3, -3]], dtype=float)
    assert np.allclose(x, expm(a_mat * 1.0) @ [1.0, 0, 0], atol=1e-8)


def test_divergence_is_reported_not_silent() -> None:
    """A state that overflows raises with the time, instead of returning NaN."""
    plant = PhaseVariablePlant(1, lambda x: x[0] ** 3, lambda x: 1.0)
    with pytest.raises(FloatingPointError, match="non-finite"):
        x = [10.0]
        for k in range(100):
            x = plant.step(x, 0.0, k * 0.1, 0.1, 1)


def test_make_plant_errors_name_the_problem() -> None:
    """Bad [plant] tables get a message."""
    with pytest.raises(ValueError, match="missing"):
        make_plant({"model": "msd", "m": 1.0})
    with pytest.raises(ValueError, match="'msd' or 'linear'"):
        make_plant({"model": "rocket"})
    with pytest.raises(ValueError, match="mass m must be > 0"):
        make_plant({"model": "msd", "m": 0.0, "b": 0, "k0": 0, "k1": 0})


def test_reference_derivatives_match_finite_differences() -> None:
    """y_d^(k+1) is the derivative of y_d^(k)."""
    ref = MultiSine(amplitude=(0.5, 0.1), omega_rad_s=(1.0, 3.0), phase_rad=(0.2, -1.0),
                    offset=0.3)
    t, h = 1.3, 1e-5
    d0 = ref.derivatives(t, 4)
    dm, dp = ref.derivatives(t - h, 4), ref.derivatives(t + h, 4)
    for k in range(4):
        assert (dp[k] - dm[k]) / (2 * h) == pytest.approx(d0[k + 1], rel=1e-6, abs=1e-7)
    assert make_reference({"amplitude": 0.5}).derivatives(0.0, 1)[1] == pytest.approx(0.5)


def test_disturbance_bound_pulses_and_determinism() -> None:
    """The continuous part stays within bound(); pulses ramp; the same seed repeats."""
    spec = {"bias": 0.003, "sine_amplitude": [0.003], "sine_omega_rad_s": [7.0],
            "sine_phase_rad": [0.0], "noise": 0.002, "seed": 4}
    a = make_disturbance(spec)
    b = make_disturbance(spec)
    vals = []
    for k in range(2000):
        a.begin_period(k)
        b.begin_period(k)
        assert a(k * 1e-3) == b(k * 1e-3)
        vals.append(a(k * 1e-3))
    assert max(abs(v) for v in vals) <= a.bound() + 1e-12
    assert a.bound() == pytest.approx(0.008)
    p = Pulse(1.0, 2.0, 10.0, rise_s=0.2)
    assert p.value(0.99) == 0.0 and p.value(1.1) == pytest.approx(5.0)
    assert p.value(1.5) == 10.0 and p.value(1.9) == pytest.approx(5.0) and p.value(2.0) == 0.0
    with pytest.raises(ValueError, match="rise_s"):
        make_disturbance({"pulses": [{"start_s": 0, "end_s": 1, "amplitude": 1, "rise_s": 0.6}]})
    with pytest.raises(ValueError, match="missing"):
        make_disturbance({"pulses": [{"start_s": 0, "amplitude": 1}]})
    assert math.isfinite(make_disturbance({})(0.0))
