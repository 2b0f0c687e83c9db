"""The g network: bias-only where g barely varies over the region, neurons where it varies
more than 1.5x (the levitated ball's 1/x^2, 33x), fitted with positive weights whose boxes
keep one sign (A7); the design meets its target and its campaign over the a-priori ranges
is accepted."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from host_sim.design.designer import train, training_samples
from host_sim.design.g_network import G_RATIO, g_grid, smallest_estimate
from host_sim.design.training import regressor_matrix
from host_sim.plant import plantfile


def test_the_grid_follows_the_states_g_depends_on() -> None:
    assert g_grid([True, False]) == [16, 1]
    assert g_grid([True, True]) == [4, 4]
    assert g_grid([False, True, True, True]) == [1, 2, 2, 2]
    assert np.prod(g_grid([True] * 4)) <= 16


def test_a_library_plant_whose_g_is_constant_over_the_region_keeps_a_bias_only_g() -> None:
    p = train(plantfile.find("msd")).params
    assert p["g"]["centres"] == [] and len(p["g"]["theta0"]) == 1
    assert p["meta"]["g_region_ratio"] <= G_RATIO


def test_the_levitated_ball_gets_a_g_network_that_follows_its_gain() -> None:
    model = plantfile.find("maglev")
    p = train(model).params
    g = p["g"]
    assert p["meta"]["g_region_ratio"] > 30.0
    assert len(g["centres"]) == 16 and p["actuator"]["input_sign"] == -1
    assert p["actuator"]["u_min"] == 0.0
    # every weight's Omega_delta keeps one sign (the firmware's A7 check), and the smallest
    # estimate the law can form is above zero everywhere
    assert min(a - g["delta"] for a in g["lower"]) > 0.0
    x = training_samples(model)
    assert np.all(smallest_estimate(g, p["g_m"], x) > 0.0)
    # at the training values g_hat(theta0) follows -g = k/(m x1^2) over the region far
    # better than the best constant could (which is off by a factor of about 5.7 at an end)
    xi = regressor_matrix(x, np.array(g["centres"]), np.array(g["sigma"]))
    truth = -np.asarray(model.g([x[:, 0], x[:, 1]], model.nominal()), dtype=float)
    rel = np.abs(xi @ np.array(g["theta0"]) - truth) / truth
    assert np.max(rel) < 0.35 and float(np.median(rel)) < 0.1
    assert p["meta"]["g_fit_max_relative_error"] == pytest.approx(float(np.max(rel)), rel=1e-6)


def test_the_levitated_balls_campaign_over_its_ranges_is_accepted(tmp_path) -> None:
    """300 runs over the mass and coil constant's a-priori ranges, x0 spread and noise: every
    run passes (the tracking target included), so the 95 % lower bound, 98.8 %, clears 98."""
    text = (REPO / "host_sim" / "campaigns" / "maglev.toml").read_text()
    camp = tmp_path / "maglev.toml"
    scenario = REPO / "host_sim" / "plants" / "designs" / "maglev_scenario.toml"
    camp.write_text(text.replace("runs = 1000", "runs = 300").replace(
        'scenario = "../plants/designs/maglev_scenario.toml"', f'scenario = "{scenario}"'))
    proc = subprocess.run([sys.executable, "-m", "host_sim", "campaign", str(camp), "--out",
                           str(tmp_path / "out"), "--require", "98", "-q"],
                          capture_output=True, text=True, cwd=REPO, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["accepted"] is True
    assert "300 of 300 runs passed" in proc.stdout
