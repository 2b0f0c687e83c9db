"""Scenario files: the shipped one loads; bad ones say which field is wrong."""
from __future__ import annotations

import pytest

from conftest import PAPER_PARAMS
from host_sim.sil import params as params_mod
from host_sim.sil import scenario


def test_paper_scenario_loads(paper_scenario) -> None:
    assert paper_scenario.duration_s == 20.0
    assert paper_scenario.params_path == PAPER_PARAMS
    names = [c.name for c in paper_scenario.cases]
    assert names[:3] == ["fixed", "adapt", "adapt_sw"]
    assert paper_scenario.case("fixed").overrides == {"adapt": False, "switching": False}
    with pytest.raises(ValueError, match="no case 'nope'"):
        paper_scenario.case("nope")


GOOD = """duration_s = 1
params = "p.json"
[plant]
model = "msd"
m = 0.1
b = 0.5
k0 = 0.05
k1 = 5.0
[reference]
amplitude = [0.5]
omega_rad_s = [1.0]
phase_rad = [0.0]
[disturbance]
noise = 0.002
[[cases]]
name = "a"
"""


def test_the_base_of_the_bad_scenarios_is_good(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(GOOD)
    sc = scenario.load(path)
    assert sc.disturbance["noise"] == 0.002 and sc.plant["m"] == 0.1


@pytest.mark.parametrize("old, new, message", [
    ('params = "p.json"\n', "", r"s\.toml: params: missing"),
    ("duration_s = 1", "durration_s = 1",
     r"s\.toml: top level: unknown key 'durration_s'; did you mean 'duration_s'\?"),
    ("duration_s = 1", "duration_s = -1", r"s\.toml: duration_s: Input should be greater than 0"),
    ("duration_s = 1", 'duration_s = "20 s"',
     r"s\.toml: duration_s: Input should be a valid number \(got '20 s'\)"),
    ("m = 0.1", "m = -0.1", r"s\.toml: plant\.m: Input should be greater than 0"),
    ("noise = 0.002", "nosie = 0.002",
     r"s\.toml: disturbance: unknown key 'nosie'; did you mean 'noise'\?"),
    ("omega_rad_s = [1.0]", "omega_rads = [1.0]",
     r"s\.toml: reference: unknown key 'omega_rads'; did you mean 'omega_rad_s'\?"),
    ("k1 = 5.0", "k1 = 5.0\nk2 = 1.0", r"s\.toml: plant: unknown key 'k2'"),
    ('name = "a"', 'title = "x"', r"s\.toml: cases\[0\]\.name: missing"),
    ('name = "a"', 'name = "a"\n[[cases]]\nname = "a"', "unique"),
    ('name = "a"', 'name = "a"\noverrides = { k_S = 1.0 }',
     r"s\.toml: cases\[0\]: overrides: unknown key 'k_S'; did you mean 'k_s'\?"),
    ('name = "a"', 'name = "a"\nadpt = true',
     r"s\.toml: cases\[0\]: unknown key 'adpt'; did you mean 'adapt'\?"),
    ('name = "a"', 'name = "a"\npulses = [{start_s = 2.0, end_s = 1.0, amplitude = 1.0}]',
     "end_s = 1.0 is before start_s = 2.0"),
    ('model = "msd"', 'model = "mds"', r"plant: Input tag 'mds' found using 'model' does not"),
    ("duration_s = 1", "duration_s = [", "not valid TOML"),
])
def test_bad_scenarios(tmp_path, old: str, new: str, message: str) -> None:
    assert old in GOOD
    path = tmp_path / "s.toml"
    path.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ValueError, match=message):
        scenario.load(path)


def test_a_directory_or_binary_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(ValueError, match="is a directory"):
        scenario.load(tmp_path)
    (tmp_path / "b.toml").write_bytes(b"\xff\xfe")
    with pytest.raises(ValueError, match="not UTF-8"):
        scenario.load(tmp_path / "b.toml")


def test_missing_scenario_file(tmp_path) -> None:
    with pytest.raises(ValueError, match="no such scenario file"):
        scenario.load(tmp_path / "none.toml")


def test_overrides_are_checked(paper_params) -> None:
    p = params_mod.with_overrides(paper_params, {"adapt": False, "actuator.u_max": 3.0})
    assert p["adapt"] is False and p["actuator"]["u_max"] == 3.0
    assert paper_params["actuator"]["u_max"] == 10.0  # the original is untouched
    with pytest.raises(ValueError, match="not a parameter that a case may change"):
        params_mod.with_overrides(paper_params, {"f.theta0": [0]})
