"""Scenario files: the shipped one loads; bad ones say which field is wrong."""
from __future__ import annotations

import pytest
from conftest import PAPER_PARAMS

from host_sim import params as params_mod
from host_sim import scenario


def test_paper_scenario_loads(paper_scenario) -> None:
    assert paper_scenario.duration_s == 20.0
    assert paper_scenario.params_path == PAPER_PARAMS
    names = [c.name for c in paper_scenario.cases]
    assert names[:3] == ["fixed", "adapt", "adapt_sw"]
    assert paper_scenario.case("fixed").overrides == {"adapt": False, "switching": False}
    with pytest.raises(ValueError, match="no case 'nope'"):
        paper_scenario.case("nope")


@pytest.mark.parametrize("body, message", [
    ("duration_s = 1\n", "missing field 'params'"),
    ("durration_s = 1\n", "unknown top-level"),
    ("duration_s = -1\nparams='p.json'\n[plant]\n[reference]\n", "duration_s must be > 0"),
    ("duration_s = 1\nparams='p.json'\n[plant]\n[reference]\n[[cases]]\ntitle='x'\n",
     "missing field 'name'"),
    ("duration_s = 1\nparams='p.json'\n[plant]\n[reference]\n[[cases]]\nname='a'\n"
     "[[cases]]\nname='a'\n", "unique"),
    ("duration_s = 1\nparams='p.json'\n[plant]\n[reference]\n[[cases]]\nname='a'\nadpt=1\n",
     "unknown field"),
    ("duration_s = [\n", "not valid TOML"),
])
def test_bad_scenarios(tmp_path, body: str, message: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(body)
    with pytest.raises(ValueError, match=message):
        scenario.load(path)


def test_missing_scenario_file(tmp_path) -> None:
    with pytest.raises(ValueError, match="no such scenario file"):
        scenario.load(tmp_path / "none.toml")


def test_overrides_are_checked(paper_params) -> None:
    p = params_mod.with_overrides(paper_params, {"adapt": False, "actuator.u_max": 3.0})
    assert p["adapt"] is False and p["actuator"]["u_max"] == 3.0
    assert paper_params["actuator"]["u_max"] == 10.0  # the original is untouched
    with pytest.raises(ValueError, match="not a parameter that a case may change"):
        params_mod.with_overrides(paper_params, {"f.theta0": [0]})
