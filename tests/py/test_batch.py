"""Batched SIL gives every run its one-run SIL trajectory (issue 11's engine)."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from host_sim.plant import plantfile
from host_sim.sil.batch import BatchController, run_batch
from host_sim.sil.native import SilController
from host_sim.sil.runner import run_case


def _one_run(sc, case_name, params, values, x0, seed, scale=1.0, amplitude=None):
    """The one-run SIL of run i as a campaign's replay scenario would describe it."""
    one = copy.deepcopy(sc)
    one.plant = {**sc.plant, "parameters": values, "x0": list(x0)}
    dist = dict(sc.disturbance, seed=seed)
    dist["bias"] = dist.get("bias", 0.0) * scale
    dist["sine_amplitude"] = [a * scale for a in dist.get("sine_amplitude", [])]
    one.disturbance = dist
    if amplitude is not None:
        one.reference = {**sc.reference, "amplitude": list(amplitude)}
    case = one.case(case_name)
    case.pulses = [{**q, "amplitude": q["amplitude"] * scale} for q in case.pulses]
    return run_case(one, case, SilController, params=params)


def test_a_batch_is_its_runs_one_by_one(paper_scenario, paper_params) -> None:
    sc = copy.deepcopy(paper_scenario)
    sc.duration_s = 1.5
    sc.transient_s = 0.5
    case = sc.case("pulse_fixed_sw")
    case.pulses = [{"start_s": 0.5, "end_s": 1.2, "amplitude": 60.0, "rise_s": 0.1}]
    model = plantfile.find("msd")
    values = [dict(sc.plant["parameters"]), {**sc.plant["parameters"], "m": 0.2},
              {**sc.plant["parameters"], "b": 0.3, "k1": 2.0}]
    x0 = np.array([[-0.5, 0.0], [-0.4, 0.1], [-0.5, 0.0]])
    seeds = [1, 1, 7]
    scale = np.array([1.0, 0.5, 1.1])
    amps = np.array([[0.5], [0.3], [0.45]])
    b = run_batch(sc, case, model, values, params=paper_params, x0=x0, noise_seeds=seeds,
                  dist_scale=scale, amplitudes=amps)
    assert b.x.shape == (1500, 3, 2)
    after = b.t >= sc.transient_s
    for i, v in enumerate(values):
        r = _one_run(sc, "pulse_fixed_sw", paper_params, v, x0[i], seeds[i], scale[i], amps[i])
        assert np.array_equal(b.x[:, i, :], r.x), i
        assert np.array_equal(b.yd[:, i, :], r.yd), i
        assert np.array_equal(b.u[:, i], r.col("u")), i
        assert np.array_equal(b.s[:, i], r.col("S")), i
        assert b.counters[i] == r.counters, i
        # the streamed metrics are those of the whole trajectory
        assert b.metrics.peak_s[i] == np.max(np.abs(r.col("S")[after]))
        e = r.x[after, 0] - r.yd[after, 0]
        assert b.metrics.sum_e2[i] == pytest.approx(np.sum(e * e), rel=1e-12)
        assert b.metrics.limited[i] == np.sum(np.abs(r.col("u")) >= paper_params["actuator"]
                                              ["u_max"])
    assert b.metrics.n_after == int(np.sum(after))
    assert not np.array_equal(b.x[:, 0], b.x[:, 1])  # the runs did differ
    lean = run_batch(sc, case, model, values, params=paper_params, x0=x0, noise_seeds=seeds,
                     dist_scale=scale, amplitudes=amps, keep=False)
    assert lean.x is None and lean.u is None
    assert np.array_equal(lean.metrics.peak_s, b.metrics.peak_s)
    assert np.array_equal(lean.metrics.sum_e2, b.metrics.sum_e2)
    # metrics only: the C chunk loop on the compiled plant (issue 23), the same bits
    assert set(lean.seconds) == {"compiled loop"} and lean.engine.startswith("compiled C")


def test_measurement_noise_is_what_the_controller_sees(paper_scenario, paper_params) -> None:
    sc = copy.deepcopy(paper_scenario)
    sc.duration_s = 0.4
    sc.disturbance = {**sc.disturbance, "measurement_noise": [1e-3, 2e-2]}
    case = sc.case("adapt_sw")
    model = plantfile.find("msd")
    values = [dict(sc.plant["parameters"]), {**sc.plant["parameters"], "m": 0.3}]
    x0 = np.array([[-0.5, 0.0], [-0.45, 0.0]])
    b = run_batch(sc, case, model, values, params=paper_params, x0=x0, noise_seeds=[3, 4])
    clean = copy.deepcopy(sc)
    clean.disturbance = {**sc.disturbance, "measurement_noise": []}
    for i, v in enumerate(values):
        r = _one_run(sc, "adapt_sw", paper_params, v, x0[i], [3, 4][i])
        assert np.array_equal(b.x[:, i, :], r.x), i
        assert np.array_equal(b.u[:, i], r.col("u")), i
        # the controller was given x + v with |v_j| <= w_j, v not all zero; x is the truth
        v_seen = r.x_in - r.x
        assert np.all(np.abs(v_seen) <= np.array([1e-3, 2e-2]))
        assert np.std(v_seen[:, 1]) > 1e-3
        q = _one_run(clean, "adapt_sw", paper_params, v, x0[i], [3, 4][i])
        assert not np.array_equal(q.col("u"), r.col("u"))


def test_batch_controller_errors(paper_params) -> None:
    with pytest.raises(ValueError, match="batch size 0"):
        BatchController(paper_params, 0)
    bad = copy.deepcopy(paper_params)
    bad["s_lim"] = 0.001
    with pytest.raises(ValueError, match="s_lim must be > phi"):
        BatchController(bad, 2)
    with BatchController(paper_params, 2) as c:
        with pytest.raises(IndexError):
            c.counters(5)
        with pytest.raises(ValueError, match="shape"):
            c.step(0, np.zeros((2, 3)))
        m = len(paper_params["reference"]["amplitude"])
        with pytest.raises(ValueError, match="amplitudes"):
            c.set_amplitudes(0, [0.1] * (m + 1))
        with pytest.raises(ValueError, match="invalid"):
            c.set_amplitudes(1, [float("inf")] * m)
