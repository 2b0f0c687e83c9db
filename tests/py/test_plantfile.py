"""Plant files: expressions parsed safely, checked on load, and the library's msd plant
equal to the built-in one (the paper scenario now runs on it)."""
from __future__ import annotations

import copy
import subprocess
import sys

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
    ('g = "b"', 'g = "x1"', "g is 0 at"),
    ('g = "b"', 'g = "b*x1 + 1.5"', "g changes sign"),
    ('g = "b"', 'g = "sqrt(x1)"', "cannot be evaluated"),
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
