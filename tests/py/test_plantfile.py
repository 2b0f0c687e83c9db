"""Plant files: expressions parsed safely, checked on load, and the library's msd plant
equal to the built-in one (the paper scenario now runs on it)."""
from __future__ import annotations

import copy
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO
from host_sim.plant import plantfile
from host_sim.plant.dynamics import MassSpringDamper
from host_sim.report.metrics import run_metrics
from host_sim.sil.native import SilController
from host_sim.sil.runner import run_case

BASE = """name = "t"
source = "a test"
order = 2
states = [{ name = "x", unit = "m", region = [-1.0, 1.0] },
          { name = "v", unit = "m/s", region = [-1.0, 1.0] }]
[dynamics]
f = "-a*x1 - c*x2"
g = "b"
[parameters]
a = { nominal = 2.0, range = [1.0, 3.0] }
b = { nominal = 1.0, range = [0.5, 2.0] }
c = { nominal = 0.1, range = [0.0, 0.2] }
[target]
text = "none"
rms_e_max = 1.0
"""


def _write(tmp_path, text: str):
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


def test_an_expression_plant_loads_and_steps(tmp_path) -> None:
    m = plantfile.load(_write(tmp_path, BASE))
    plant = m.plant({"a": 3.0})
    assert plant.f([0.5, -1.0]) == pytest.approx(-3.0 * 0.5 + 0.1)
    assert plant.g([0.0, 0.0]) == 1.0
    x = np.array([[0.1, 0.2, 0.3], [0.0, 1.0, -1.0]])
    assert np.allclose(m.f(list(x), m.nominal()), -2.0 * x[0] - 0.1 * x[1])
    assert m.g(list(x), m.nominal()).shape == (3,)


@pytest.mark.parametrize("old, new, message", [
    ('f = "-a*x1 - c*x2"', 'f = "-a*x1 - q*x2"', "unknown symbol 'q'"),
    ('f = "-a*x1 - c*x2"', 'f = "__import__(\'os\').system(\'true\')"',
     "unknown symbol '__import__'"),
    ('f = "-a*x1 - c*x2"', 'f = "x1.real"', "'.' is not allowed"),
    ('f = "-a*x1 - c*x2"', 'f = "x1[0]"', r"'\[' is not allowed"),
    ('f = "-a*x1 - c*x2"', 'f = "x3"', "unknown symbol 'x3'"),
    ('f = "-a*x1 - c*x2"', 'f = "-a*x1 +"', "cannot parse"),
    ('f = "-a*x1 - c*x2"', 'f = "1/(x1 - x1)"', "is not finite"),
    ('g = "b"', 'g = "x1"', r"dynamics\.g: g changes sign or reaches 0 inside the region: "
                            r"g\(x1=0\) = 0"),
    ('g = "b"', 'g = "b*x1 + 1.5"', "g changes sign"),
    ('g = "b"', 'g = "sqrt(x1)"', r"g takes sqrt\(x1\), whose base x1 is negative"),
    ('order = 2', 'order = 3', "order 3 needs 3 states"),
    ('order = 2', 'order = 5', "order: Input should be less than or equal to 4"),
    ('a = { nominal = 2.0, range = [1.0, 3.0] }', 'a = { nominal = 5.0, range = [1.0, 3.0] }',
     "outside range"),
    ('a = { nominal = 2.0, range = [1.0, 3.0] }', 'x1 = { nominal = 2.0, range = [1.0, 3.0] }',
     "are state names"),
    ('rms_e_max = 1.0', 'rms_e_mx = 1.0', "did you mean 'rms_e_max'"),
])
def test_bad_plant_files_say_what_is_wrong(tmp_path, old: str, new: str, message: str) -> None:
    assert old in BASE
    path = _write(tmp_path, BASE.replace(old, new))
    with pytest.raises(ValueError, match=message) as exc:
        plantfile.load(path)
    assert str(path) in str(exc.value)


def test_a_python_class_plant(tmp_path, monkeypatch) -> None:
    monkeypatch.syspath_prepend(str(REPO / "tests" / "py"))
    text = BASE.replace('[dynamics]\nf = "-a*x1 - c*x2"\ng = "b"\n',
                        'python = "plants_for_tests.pendulum:Pendulum"\n')
    text = text.replace('a = { nominal = 2.0, range = [1.0, 3.0] }\n'
                        'b = { nominal = 1.0, range = [0.5, 2.0] }\n'
                        'c = { nominal = 0.1, range = [0.0, 0.2] }',
                        'g0 = { nominal = 9.81, range = [9.81, 9.81] }\n'
                        'l = { nominal = 0.5, range = [0.4, 0.6] }\n'
                        'm = { nominal = 0.2, range = [0.1, 0.3] }\n'
                        'c = { nominal = 0.1, range = [0.0, 0.2] }')
    m = plantfile.load(_write(tmp_path, text))
    assert m.plant().g([0.0, 0.0]) == pytest.approx(1.0 / (0.2 * 0.25))
    bad = text.replace("pendulum:Pendulum", "pendulum:Nothing")
    with pytest.raises(ValueError, match="pendulum:Nothing"):
        plantfile.load(_write(tmp_path, bad))


def test_the_library_msd_is_the_builtin_msd(paper_scenario) -> None:
    """The paper scenario runs on host_sim/plants/msd.toml now; the built-in model gives the
    same run to rounding (|dx| ~ 1e-15, u identical), so make paper is unchanged."""
    assert paper_scenario.plant["model"] == "file"
    m = plantfile.find("msd")
    p_file = m.plant(paper_scenario.plant["parameters"])
    p_code = MassSpringDamper(m=0.1, b=0.5, k0=0.05, k1=5.0).plant()
    for x in ([0.1, 0.2], [-0.7, 0.5], [0.0, -0.3]):
        assert p_file.f(x) == pytest.approx(p_code.f(x), rel=1e-15, abs=1e-15)
        assert p_file.g(x) == p_code.g(x)
    builtin = copy.deepcopy(paper_scenario)
    builtin.plant = {"model": "msd", "m": 0.1, "b": 0.5, "k0": 0.05, "k1": 5.0, "k": 1.0,
                     "x0": [-0.5, 0.0]}
    a = run_case(paper_scenario, paper_scenario.case("pulse_fixed_sw"), SilController)
    b = run_case(builtin, builtin.case("pulse_fixed_sw"), SilController)
    assert np.max(np.abs(a.x - b.x)) < 1e-12
    assert np.array_equal(a.col("u"), b.col("u"))


def test_the_msd_target_holds_in_the_paper_run(paper_scenario) -> None:
    m = plantfile.find("msd")
    r = run_case(paper_scenario, paper_scenario.case("adapt_sw"), SilController)
    assert run_metrics(r, paper_scenario.transient_s)["rms_e"] <= m.spec.target.rms_e_max


def test_plants_lists_the_library() -> None:
    proc = subprocess.run([sys.executable, "-m", "host_sim", "plants"], capture_output=True,
                          text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "msd: order 2, 5 parameters, target RMS e <= 0.001 m after 2 s, adapt_sw case of " \
           "paper.toml" in lines
    proc = subprocess.run([sys.executable, "-m", "host_sim", "plants", "nosuch"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2 and "neither a plant file nor a library plant" in proc.stderr


# a parameter in a denominator that reaches zero ------------------------------------------

@pytest.mark.parametrize("b", ["b = { nominal = 0.0, range = [0.0, 2.0] }",
                               "b = { nominal = 1.0, range = [0.0, 2.0] }",
                               "b = { nominal = 1.0, range = [-1.0, 2.0] }"])
def test_a_parameter_that_reaches_zero_in_a_denominator_is_named(tmp_path, b: str) -> None:
    """A ZeroDivisionError (or 'f or g cannot be evaluated', naming neither) before."""
    path = _write(tmp_path, BASE.replace('g = "b"', 'g = "1/b"').replace(
        "b = { nominal = 1.0, range = [0.5, 2.0] }", b))
    with pytest.raises(ValueError,
                       match=r"dynamics\.g: g divides by b, which .* b=0(?![.\d])") as exc:
        plantfile.load(path)
    assert str(exc.value).startswith(f"{path}: dynamics.g: ")


def test_a_scenario_value_that_divides_by_zero_is_named(tmp_path) -> None:
    """The scenario's [plant] parameters set m = 0 for cruise (g = 1/m): a ZeroDivisionError
    in the first step of the simulation today."""
    m = plantfile.find("cruise")
    with pytest.raises(ValueError, match=r"cruise\.toml: with m=0: dynamics\.f: f divides by m, "
                                         r"which is 0 at m=0"):
        m.plant({"m": 0.0})
    with pytest.raises(ValueError, match=r"cruise\.toml: parameters: m = nan is not a finite"):
        m.plant({"m": float("nan")})


def test_a_region_wider_than_a_double_is_named(tmp_path) -> None:
    path = _write(tmp_path, BASE.replace("[-1.0, 1.0]", "[-1e308, 1e308]", 1))
    with pytest.raises(ValueError, match=r"states\[0\]\.region: wider than a double holds"):
        plantfile.load(path)


# the schema's messages name the parameter (each failed before: 'parameters.nominal') --------

@pytest.mark.parametrize("old, new, where", [
    ("nominal = 1.0, range = [0.5, 2.0]", "nominal = nan, range = [0.5, 2.0]",
     "parameters.b.nominal: Input should be a finite number"),
    ("nominal = 1.0, range = [0.5, 2.0]", "nominal = inf, range = [0.5, 2.0]",
     "parameters.b.nominal: Input should be a finite number"),
    ("nominal = 1.0, range = [0.5, 2.0]", "nominal = 1.0, range = [2.0, 0.5]",
     "parameters.b.range: range [2.0, 0.5] is reversed"),
    ("nominal = 1.0, range = [0.5, 2.0]", "nominal = 1.0, range = [0.5, nan]",
     "parameters.b.range[1]: Input should be a finite number"),
    ("nominal = 1.0, range = [0.5, 2.0]", "nominal = 5.0, range = [0.5, 2.0]",
     "parameters.b: nominal 5.0 is outside range [0.5, 2.0]"),
    ("nominal = 1.0, range = [0.5, 2.0]", "nominal = 1.0, range = [0.5, 2.0], unt = \"s\"",
     "parameters.b: unknown key 'unt'; did you mean 'unit'?"),
])
def test_a_bad_parameter_is_named(tmp_path, old: str, new: str, where: str) -> None:
    path = _write(tmp_path, BASE.replace(old, new))
    with pytest.raises(ValueError) as exc:
        plantfile.load(path)
    assert str(exc.value).startswith(f"{path}: {where}"), str(exc.value)


def test_too_many_parameters_are_refused(tmp_path) -> None:
    """42 parameters: 3**43 corners, 15 GB and counting before."""
    many = "".join(f"p{i} = {{ nominal = 1.0, range = [0.5, 2.0] }}\n" for i in range(40))
    path = _write(tmp_path, BASE.replace("[target]", many + "[target]"))
    with pytest.raises(ValueError, match="parameters: .*at most 16"):
        plantfile.load(path)


def test_sixteen_parameters_load_quickly_and_their_corners_are_bounded(tmp_path) -> None:
    many = "".join(f"p{i} = {{ nominal = 1.0, range = [0.5, 2.0] }}\n" for i in range(13))
    g = "b + " + " + ".join(f"p{i}" for i in range(13))
    path = _write(tmp_path, BASE.replace('g = "b"', f'g = "{g}"').replace(
        "[target]", many + "[target]"))
    t0 = time.process_time()
    m = plantfile.load(path)
    assert time.process_time() - t0 < 2.0
    corners = m.corners()
    assert len(corners) <= plantfile.MAX_CORNERS
    assert ([-1.0, -1.0], {k: v.range[0] for k, v in m.spec.parameters.items()}) in corners


# what is not a plant file ([Errno 21] before) ------------------------------------------------

def test_a_directory_is_not_a_plant_file(tmp_path) -> None:
    (tmp_path / "d.toml").mkdir()
    with pytest.raises(ValueError, match=r"d\.toml: is a directory, not a plant file"):
        plantfile.load(tmp_path / "d.toml")
    proc = subprocess.run([sys.executable, "-m", "host_sim", "plants", str(tmp_path)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == (f"host_sim: error: {tmp_path}: is a directory, not a plant "
                                   "file")


# the library still loads, its check well under a second -----------------------------------

@pytest.mark.parametrize("path", sorted((REPO / "host_sim" / "plants").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_every_library_plant_loads_and_its_region_check_is_quick(path: Path) -> None:
    m = plantfile.load(path)
    t0 = time.process_time()
    plantfile.check_model(m)
    assert time.process_time() - t0 < 0.5
