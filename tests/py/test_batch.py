"""Batched SIL gives every run its one-run SIL trajectory (issue 11's engine)."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from host_sim import plantfile
from host_sim.batch import BatchController, run_batch
from host_sim.runner import run_case
from host_sim.sil import SilController


def test_a_batch_is_its_runs_one_by_one(paper_scenario, paper_params) -> None:
    sc = copy.deepcopy(paper_scenario)
    sc.duration_s = 1.5
    case = sc.case("pulse_fixed_sw")
    case.pulses = [{"start_s": 0.5, "end_s": 1.2, "amplitude": 60.0, "rise_s": 0.1}]
    model = plantfile.find("msd")
    values = [dict(sc.plant["parameters"]), {**sc.plant["parameters"], "m": 0.2},
              {**sc.plant["parameters"], "b": 0.3, "k1": 2.0}]
    x0 = np.array([[-0.5, 0.0], [-0.4, 0.1], [-0.5, 0.0]])
    seeds = [1, 1, 7]
    b = run_batch(sc, case, model, values, params=paper_params, x0=x0, noise_seeds=seeds)
    assert b.x.shape == (1500, 3, 2)
    for i, v in enumerate(values):
        one = copy.deepcopy(sc)
        one.plant = {**sc.plant, "parameters": v, "x0": list(x0[i])}
        one.disturbance = {**sc.disturbance, "seed": seeds[i]}
        r = run_case(one, one.case("pulse_fixed_sw"), SilController, params=paper_params)
        assert np.array_equal(b.x[:, i, :], r.x), i
        assert np.array_equal(b.u[:, i], r.col("u")), i
        assert np.array_equal(b.s[:, i], r.col("S")), i
        assert b.counters[i] == r.counters, i
    assert not np.array_equal(b.x[:, 0], b.x[:, 1])  # the runs did differ


def test_batch_controller_errors(paper_params) -> None:
    with pytest.raises(ValueError, match="batch size 0"):
        BatchController(paper_params, 0)
    bad = copy.deepcopy(paper_params)
    bad["s_lim"] = 0.001
    with pytest.raises(ValueError, match="s_lim must be > phi"):
        BatchController(bad, 2)
    with BatchController(paper_params, 2) as c, pytest.raises(IndexError):
        c.counters(5)
