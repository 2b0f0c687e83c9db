"""SIL: the firmware core in-process; determinism, agreement with the numpy law, bad input."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from host_sim.sil.native import SilController
from host_sim.sil.numpy_law import NumpyController
from host_sim.sil.runner import run_case
from host_sim.sil.scenario import Case


def test_runs_are_deterministic(paper_scenario, paper_params) -> None:
    """Two SIL runs of the same case are identical bit for bit."""
    case = paper_scenario.case("pulse_fixed_sw")
    a = run_case(paper_scenario, case, SilController, params=paper_params)
    b = run_case(paper_scenario, case, SilController, params=paper_params)
    assert np.array_equal(a.record, b.record)
    assert np.array_equal(a.x, b.x)


@pytest.mark.parametrize("case_name, antiwindup, mode", [
    ("adapt", "freeze", "paper"), ("pulse_fixed_sw", "freeze", "paper"),
    ("pulse_step_adapt_sw", "freeze", "paper"), ("pulse_step_adapt_sw", "uc", "paper"),
    ("pulse_step_adapt_sw", "none", "paper"), ("pulse_fixed_sw", "freeze", "discrete"),
    ("pulse_step_adapt_sw", "uc", "discrete")])
def test_firmware_agrees_with_numpy_law(paper_scenario, paper_params, case_name,
                                        antiwindup, mode) -> None:
    """On the same inputs the C core (float32) and the numpy law (float64) agree closely.

    The two implementations were written separately from the notes; float32 rounding over
    20,000 adaptation steps bounds the agreement (a relative 1e-3 of each signal's range).
    """
    params = copy.deepcopy(paper_params)
    params["actuator"]["antiwindup"] = antiwindup
    params["switching_mode"] = mode
    r = run_case(paper_scenario, paper_scenario.case(case_name), SilController, params=params)
    ref = NumpyController(r.params)
    out = np.empty_like(r.record)
    for k in range(len(r.t)):
        ref.step(k * 1000, r.x[k], r.yd[k])
        out[k] = ref.record
    for name in ("u", "u_c", "u_sw", "S", "S_delta", "den", "theta_f_0", "theta_f_4",
                 "theta_g_0"):
        i = r.columns.index(name)
        scale = max(np.max(np.abs(out[:, i])), 1e-3)
        assert np.max(np.abs(r.record[:, i] - out[:, i])) < 1e-3 * scale, name
    assert np.array_equal(r.col("flags"), out[:, r.columns.index("flags")])
    assert r.counters == ref.counters()


@pytest.mark.parametrize("antiwindup", ["freeze", "uc"])
def test_a_one_sided_actuator_range_holds_and_agrees_with_the_numpy_law(
        paper_scenario, paper_params, antiwindup: str) -> None:
    """actuator.u_min = 0 (a heater's or a coil's range [0, u_max]): the command never goes
    below 0, the lower limit is flagged where the law asked for less, and the C core and the
    numpy law still agree as in the symmetric case."""
    params = copy.deepcopy(paper_params)
    params["actuator"]["u_min"] = 0.0
    params["actuator"]["antiwindup"] = antiwindup
    r = run_case(paper_scenario, paper_scenario.case("pulse_step_adapt_sw"), SilController,
                 params=params)
    u, u_law, flags = r.col("u"), r.col("u_law"), r.col("flags").astype(int)
    assert np.min(u) >= 0.0 and np.max(u) <= 10.0
    below = u_law < 0.0
    assert np.sum(below) > 100  # the paper's run asks for negative forces
    assert np.all(flags[below] & 0x02)  # CTL_FLAG_MAG_LIMIT
    ref = NumpyController(r.params)
    out = np.empty_like(r.record)
    for k in range(len(r.t)):
        ref.step(k * 1000, r.x[k], r.yd[k])
        out[k] = ref.record
    for name in ("u", "u_c", "S", "theta_f_0", "theta_g_0"):
        i = r.columns.index(name)
        scale = max(np.max(np.abs(out[:, i])), 1e-3)
        assert np.max(np.abs(r.record[:, i] - out[:, i])) < 1e-3 * scale, name
    assert np.array_equal(r.col("flags"), out[:, r.columns.index("flags")])
    assert r.counters == ref.counters()


def test_a_negative_g_with_input_sign_minus_one_is_the_mirror_image(
        paper_scenario, paper_params) -> None:
    """The paper's plant written with k = -1 (g < 0) and controlled with actuator.input_sign =
    -1 moves exactly as the k = +1 plant under the plain controller, with u negated; the numpy
    law agrees with the C core on it."""
    case = paper_scenario.case("pulse_step_adapt_sw")
    a = run_case(paper_scenario, case, SilController, params=paper_params)
    sc = copy.deepcopy(paper_scenario)
    sc.plant["parameters"] = dict(sc.plant["parameters"], k=-1.0)
    params = copy.deepcopy(paper_params)
    params["actuator"]["input_sign"] = -1
    b = run_case(sc, case, SilController, params=params)
    assert np.array_equal(a.x, b.x)
    assert np.array_equal(b.col("u"), -a.col("u"))
    assert np.array_equal(b.col("u_c"), a.col("u_c"))
    assert np.array_equal(b.col("flags"), a.col("flags"))
    ref = NumpyController(b.params)
    out = np.empty_like(b.record)
    for k in range(len(b.t)):
        ref.step(k * 1000, b.x[k], b.yd[k])
        out[k] = ref.record
    for name in ("u", "u_c", "S", "theta_g_0"):
        i = b.columns.index(name)
        scale = max(np.max(np.abs(out[:, i])), 1e-3)
        assert np.max(np.abs(b.record[:, i] - out[:, i])) < 1e-3 * scale, name
    assert np.array_equal(b.col("flags"), out[:, b.columns.index("flags")])


def test_the_symmetric_default_is_the_range_written_out(paper_scenario, paper_params) -> None:
    """No actuator.u_min is u_min = -u_max, bit for bit."""
    case = paper_scenario.case("pulse_step_adapt_sw")
    a = run_case(paper_scenario, case, SilController, params=paper_params)
    params = copy.deepcopy(paper_params)
    params["actuator"]["u_min"] = -params["actuator"]["u_max"]
    b = run_case(paper_scenario, case, SilController, params=params)
    assert np.array_equal(a.record, b.record) and np.array_equal(a.x, b.x)


def test_rejected_inputs_are_counted_and_safe(paper_params) -> None:
    """NaN/Inf and repeated times give the safe output and counters, never a crash."""
    c = SilController(paper_params)
    assert c.step(1000, [0.0, 0.0], [0.0, 0.0, 0.0]) == 0
    theta_before = c.record[c.index["theta_g_0"]]
    assert c.step(2000, [math.nan, 0.0], [0.0, 0.0, 0.0]) == -20
    assert c.u == paper_params["u_safe"]
    assert c.step(3000, [0.0, 0.0], [0.0, math.inf, 0.0]) == -20
    assert c.step(3000, [0.0, 0.0], [0.0, 0.0, 0.0]) == 0
    assert c.step(3000, [0.0, 0.0], [0.0, 0.0, 0.0]) == -21
    assert c.record[c.index["theta_g_0"]] == theta_before
    counts = c.counters()
    assert counts["rejected_nonfinite"] == 2 and counts["rejected_time"] == 1
    assert counts["steps"] == 2
    assert c.record[c.index["rejected"]] == 3
    assert "NaN" in c.status_str(-20)


def test_bad_parameters_are_rejected_with_the_reason(paper_params) -> None:
    """The C validation message reaches Python."""
    p = copy.deepcopy(paper_params)
    p["s_lim"] = 0.005
    with pytest.raises(ValueError, match="s_lim must be > phi"):
        SilController(p)
    p = copy.deepcopy(paper_params)
    p["actuator"]["u_min"] = 10.0
    with pytest.raises(ValueError, match="u_min must be < u_max"):
        SilController(p)
    p["actuator"]["u_min"] = 1.0
    with pytest.raises(ValueError, match=r"u_safe must be in \[u_min, u_max\]"):
        SilController(p)
    p = copy.deepcopy(paper_params)
    p["actuator"]["input_sign"] = 0.5
    with pytest.raises(ValueError, match="input_sign"):
        SilController(p)
    p = copy.deepcopy(paper_params)
    p["g"]["lower"] = [0.1]
    with pytest.raises(ValueError, match="g box widened by delta contains zero"):
        SilController(p)
    with pytest.raises(ValueError, match="not valid JSON"):
        SilController("{not json")


def test_third_order_plant_tracks(paper_scenario) -> None:
    """The same firmware controls a third-order chain (n = 3) with a bias-only f network."""
    params = {
        "format": "rbfctl-params/1", "order": 3, "ts_s": 0.001, "lambda": 5.0, "k_s": 10.0,
        "phi": 0.01, "s_lim": 0.5, "g_m": 0.5, "d": 0.01, "d_f": 0.01, "d_g": 1e-4,
        "adapt": True, "switching": True, "u_safe": 0.0,
        "actuator": {"u_max": 100.0, "slew_per_s": 1e5, "antiwindup": "freeze"},
        "f": {"centres": [[0, 0, 0]], "sigma": [1.0], "theta0": [0.0, 0.0],
              "lower": [-5, -5], "upper": [5, 5], "gamma": 50.0, "delta": 0.5},
        "g": {"centres": [], "sigma": [], "theta0": [1.0], "lower": [0.8], "upper": [3.0],
              "gamma": 10.0, "delta": 0.2},
    }
    sc = copy.deepcopy(paper_scenario)
    sc.plant = {"model": "linear", "a": [1.0, 2.0, 1.5], "b": 2.0, "x0": [0.0, 0.0, 0.0]}
    sc.duration_s = 10.0
    sc.disturbance = {}
    r = run_case(sc, Case("n3", "third order"), SilController, params=params)
    e = r.x[:, 0] - r.yd[:, 0]
    late = r.t > 5.0
    assert np.sqrt(np.mean(e[late] ** 2)) < 0.01
    assert r.counters["rejected_nonfinite"] == 0
