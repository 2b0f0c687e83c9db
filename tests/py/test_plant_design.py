"""host_sim design: training for orders 1..4 against plants whose f and g are known exactly,
and the paper's plant designed from its plant file as the training file designs it."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import PAPER_PARAMS, REPO
from host_sim.design.designer import design, train, training_samples
from host_sim.design.training import fit_weights, regressor_matrix
from host_sim.plant import plantfile

LIBRARY = ["cruise", "msd", "dcmotor2", "dcmotor3", "twomass", "heater", "maglev"]


def _chain(order: int) -> str:
    """x^(n) = c + b u: f and g known exactly, parameters with ranges."""
    states = ",\n  ".join(f'{{ name = "s{i}", unit = "m/s^{i}", region = [-1.0, 1.0] }}'
                          for i in range(order))
    return f"""name = "chain{order}"
source = "a test plant"
order = {order}
states = [
  {states},
]
[dynamics]
f = "c"
g = "b"
[parameters]
c = {{ nominal = 1.5, range = [1.0, 2.0] }}
b = {{ nominal = 2.0, range = [1.0, 4.0] }}
[target]
text = "RMS e <= 0.02"
rms_e_max = 0.02
[design]
u_max = 50.0
slew_per_s = 1e5
duration_s = 4.0
transient_s = 1.0
reference = {{ amplitude = [0.3], omega_rad_s = [1.0], phase_rad = [0.0] }}
"""


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_training_against_a_known_plant(tmp_path, order: int) -> None:
    path = tmp_path / f"chain{order}.toml"
    path.write_text(_chain(order))
    model = plantfile.load(path)
    tr = train(model)
    f, g = tr.params["f"], tr.params["g"]
    # f = c is exactly representable (the bias): the fit error is rounding and the ridge
    assert tr.rms_error < 1e-4 * 1.5 and tr.max_error < 1e-3 * 1.5
    # the box holds the weights refitted on the training grid at both ends of c's range, and
    # every weight's box has a width that means something (the Gaussians' weights, which
    # the ranges barely move, get the median span)
    x = training_samples(model)
    phi = regressor_matrix(x, np.array(f["centres"]), np.array(f["sigma"]))
    lower, upper = np.array(f["lower"]), np.array(f["upper"])
    for c in (1.0, 2.0):
        w = fit_weights(phi, np.full(len(x), c), 1e-6)
        assert np.all(lower <= w + 1e-9) and np.all(w <= upper + 1e-9)
        assert np.max(np.abs(phi @ w - c)) < 1e-3 * c
    assert np.all(upper - lower > 0.1) and f["delta"] > 0.0
    # g = b: bias-only, the box the range of b widened by the 10% margin, delta inside it
    assert g["lower"] == [pytest.approx(0.9)] and g["upper"] == [pytest.approx(4.4)]
    assert 0.0 < g["delta"] < g["lower"][0]
    assert tr.params["g_m"] == pytest.approx(0.5)
    assert len(f["centres"]) <= 16 and len(f["centres"][0]) == order


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_design_meets_the_target_for_every_order(tmp_path, order: int) -> None:
    path = tmp_path / f"chain{order}.toml"
    path.write_text(_chain(order))
    s = design(plantfile.load(path), tmp_path / "out", progress=False)
    assert s["target_met"], s
    p = json.loads((tmp_path / "out" / f"chain{order}_params.json").read_text())
    assert p["order"] == order and p["reference"]["amplitude"] == [0.3]


def test_the_papers_plant_file_designs_the_papers_controller(tmp_path) -> None:
    """msd.toml's [design] reproduces what paper_train.toml trains (boxes to rounding)."""
    tr = train(plantfile.find("msd"))
    shipped = json.loads(PAPER_PARAMS.read_text())
    for key in ("theta0", "lower", "upper"):
        assert np.allclose(tr.params["f"][key], shipped["f"][key], atol=1e-5), key
    assert tr.params["g"]["lower"] == shipped["g"]["lower"]
    assert tr.params["g"]["upper"] == shipped["g"]["upper"]


def test_design_command_line(tmp_path) -> None:
    proc = subprocess.run([sys.executable, "-m", "host_sim", "design", "msd", "-o",
                           str(tmp_path), "-q"], capture_output=True, text=True, cwd=REPO,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1].startswith("design msd: target met (RMS e = ")
    assert "peak |S|/S_LIM" in proc.stdout.splitlines()[-1]
    assert (tmp_path / "msd_design.md").exists() and (tmp_path / "design.png").exists()


@pytest.mark.parametrize("name", LIBRARY)
def test_every_library_plant_designs_and_meets_its_target(tmp_path, name: str) -> None:
    model = plantfile.find(name)
    s = design(model, tmp_path, progress=False)
    assert s["target_met"], s
    assert s["order"] == model.order


def test_the_library_covers_orders_1_to_4() -> None:
    assert sorted(m.order for m in plantfile.library()) == [1, 1, 2, 2, 2, 3, 4]


@pytest.mark.parametrize("name", ["cruise", "twomass"])
def test_ctl_replay_reproduces_a_designed_run(tmp_path, name: str) -> None:
    """The designed PARAMS.json drives ctl_replay too: the SIL run's inputs give its outputs."""
    import io

    from host_sim.sil import scenario
    from host_sim.sil.native import SilController
    from host_sim.sil.runner import run_case
    model = plantfile.find(name)
    s = design(model, tmp_path, progress=False)
    sc = scenario.load(s["scenario"])
    sc.duration_s = 1.0
    r = run_case(sc, sc.case("design"), SilController)
    r.inputs_csv(tmp_path / "in.csv")
    r.params_json(tmp_path / "p.json")
    proc = subprocess.run([str(REPO / "build" / "host" / "ctl_replay"), str(tmp_path / "p.json")],
                          input=(tmp_path / "in.csv").read_text(), capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    out = np.loadtxt(io.StringIO(proc.stdout), delimiter=",", skiprows=1)
    assert np.allclose(out, r.record, rtol=2e-8, atol=1e-12)


@pytest.mark.parametrize("name", LIBRARY)
def test_the_shipped_designs_are_what_design_makes(name: str) -> None:
    """host_sim/plants/designs/ holds each plant's PARAMS.json and scenario (make designs
    writes them); they must be what the plant file gives today."""
    from host_sim.design.designer import scenario_text
    folder = REPO / "host_sim" / "plants" / "designs"
    model = plantfile.find(name)
    shipped = json.loads((folder / f"{name}_params.json").read_text())
    assert shipped == json.loads(json.dumps(train(model).params))
    text = (folder / f"{name}_scenario.toml").read_text()
    assert text == scenario_text(model, f"{name}_params.json", folder)


def test_a_plant_with_negative_g_designs_with_input_sign_minus_one(tmp_path) -> None:
    """g < 0 written as physics: the design is made for v = -u (actuator.input_sign = -1, the
    boxes hold -g > 0), meets the target, and its run is the mirror of the same plant written
    with g > 0: the same motion, u negated."""
    text = _chain(2)
    neg = text.replace('name = "chain2"', 'name = "neg2"').replace('g = "b"', 'g = "-b"')
    (tmp_path / "neg2.toml").write_text(neg)
    (tmp_path / "chain2.toml").write_text(text)
    s_neg = design(plantfile.load(tmp_path / "neg2.toml"), tmp_path / "neg", progress=False)
    s_pos = design(plantfile.load(tmp_path / "chain2.toml"), tmp_path / "pos", progress=False)
    assert s_neg["target_met"] and s_pos["target_met"], (s_neg, s_pos)
    p_neg = json.loads((tmp_path / "neg" / "neg2_params.json").read_text())
    p_pos = json.loads((tmp_path / "pos" / "chain2_params.json").read_text())
    assert p_neg["actuator"]["input_sign"] == -1 and "input_sign" not in p_pos["actuator"]
    assert p_neg["g"] == p_pos["g"] and p_neg["meta"]["g_range"] == p_pos["meta"]["g_range"]
    assert min(p_neg["g"]["lower"]) > 0
    run_neg = np.loadtxt(tmp_path / "neg" / "design.csv", delimiter=",", skiprows=1)
    run_pos = np.loadtxt(tmp_path / "pos" / "design.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "pos" / "design.csv").read_text().splitlines()[0].split(",")
    u, x1 = header.index("u"), header.index("x1")
    assert np.array_equal(run_neg[:, x1], run_pos[:, x1])
    assert np.array_equal(run_neg[:, u], -run_pos[:, u])
    assert "actuator.input_sign = -1" in (tmp_path / "neg" / "neg2_design.md").read_text()


def test_a_g_that_changes_sign_is_refused_with_the_reason(tmp_path) -> None:
    """g = b (1 - 8 x^2 + 8 x^4) is b at the region's corners and centre (the plant file's
    load check) but -b/2 at x = +-0.5: the designer's samples find it."""
    text = _chain(1).replace('g = "b"', 'g = "b*(1 - 8*x1**2 + 8*x1**4)"')
    (tmp_path / "both.toml").write_text(text)
    with pytest.raises(ValueError, match="g changes sign or reaches 0"):
        train(plantfile.load(tmp_path / "both.toml"))
