"""The design rules: what host_sim design chooses where the plant file does not say, each
overridden by a [design] value; a plant file with no [design] table designs to its target."""
from __future__ import annotations

import pytest

from host_sim.design.designer import design, train
from host_sim.design.gain_check import gain_warnings
from host_sim.design.rules import resolve
from host_sim.plant import plantfile

PLANT = """name = "chain"
source = "a test plant"
order = {order}
input = {{ name = "force", unit = "N", range = [{u_min}, 50.0] }}
states = [
  {states}
]
[dynamics]
f = "c"
g = "b"
[parameters]
c = {{ nominal = 1.5, range = [1.0, 2.0] }}
b = {{ nominal = 2.0, range = [{b_lo}, 4.0] }}
[target]
text = "RMS e <= 0.02"
rms_e_max = 0.02
{design}
"""


def _write(tmp_path, order: int = 2, design_table: str = "", u_min: float = -50.0,
           b_lo: float = 1.0):
    states = ",\n  ".join(f'{{ name = "s{i}", unit = "m", region = [-1.0, 1.0] }}'
                          for i in range(order))
    path = tmp_path / "chain.toml"
    path.write_text(PLANT.format(order=order, states=states, design=design_table,
                                 u_min=u_min, b_lo=b_lo))
    return plantfile.load(path)


def test_the_layer_rule_makes_the_error_bound_the_target(tmp_path) -> None:
    d, why = resolve(_write(tmp_path, order=3))
    assert d.s_lim == pytest.approx(0.02 * 10.0**2) and d.phi == pytest.approx(0.2)
    assert "s_lim" in why and "phi" in why
    d, _ = resolve(_write(tmp_path, order=1))
    assert d.s_lim == pytest.approx(0.02) and d.phi == pytest.approx(0.002)
    assert (d.u_min, d.u_max) == (-50.0, 50.0)
    assert d.slew_per_s == pytest.approx(100.0 / (10 * 0.001))
    # the reference: about the centre of x1's region, a quarter of its width, at most 1 rad/s
    assert d.reference is not None and d.reference.offset == 0.0
    assert d.reference.amplitude == [0.5] and 0.0 < d.reference.omega_rad_s[0] <= 1.0


def test_a_design_value_overrides_its_rule(tmp_path) -> None:
    model = _write(tmp_path, design_table="[design]\nphi = 0.05\nlambda = 4.0\n")
    d, why = resolve(model)
    assert d.phi == 0.05 and "phi" not in why
    assert d.s_lim == pytest.approx(0.02 * 4.0) and "s_lim" in why


def test_k_s_and_the_gammas_follow_their_checks(tmp_path) -> None:
    """g = b over [0.05, 4]: max g / g_hat_min is large, so K_S comes down from 20 to keep
    Ts K_S g/g_hat_min at 0.9; the gammas the rule chose draw no warning from the check."""
    p = train(_write(tmp_path, b_lo=0.05)).params
    assert p["k_s"] < 20.0
    assert "k_s" in p["meta"]["rules"] and "gamma_g" in p["meta"]["rules"]
    assert gain_warnings(p) == []


def test_a_plant_without_an_actuator_range_says_where_to_write_it(tmp_path) -> None:
    text = PLANT.format(order=1, states='{ name = "s", region = [-1.0, 1.0] }', design="",
                        u_min=-1.0, b_lo=1.0).replace(', range = [-1.0, 50.0]', '')
    (tmp_path / "bare.toml").write_text(text)
    with pytest.raises(ValueError, match=r"write input = \{ \.\.\., range = \[u_min, u_max\] \}"):
        resolve(plantfile.load(tmp_path / "bare.toml"))


def test_an_actuator_range_below_zero_is_refused_with_the_reason(tmp_path) -> None:
    (tmp_path / "neg.toml").write_text(PLANT.format(
        order=1, states='{ name = "s", region = [-1.0, 1.0] }', design="", u_min=-1.0,
        b_lo=1.0).replace("range = [-1.0, 50.0]", "range = [-5.0, -1.0]"))
    with pytest.raises(ValueError, match="u_max must be > 0"):
        plantfile.load(tmp_path / "neg.toml")


@pytest.mark.parametrize("order", [1, 2, 3])
def test_a_plant_file_with_no_design_table_meets_its_target(tmp_path, order: int) -> None:
    model = _write(tmp_path, order=order)
    assert model.spec.design is None
    s = design(model, tmp_path / "out", progress=False)
    assert s["target_met"], s["line"]


def test_the_levitated_ball_has_no_design_table() -> None:
    model = plantfile.find("maglev")
    assert model.spec.design is None
    p = train(model).params
    assert p["s_lim"] == pytest.approx(1e-4 * 10.0) and p["phi"] == pytest.approx(1e-4)
    assert p["actuator"]["u_min"] == 0.0 and p["actuator"]["u_max"] == 9.0


def test_design_with_a_campaign_over_the_ranges_reports_its_pass_rate(tmp_path) -> None:
    """--campaign 1000: the levitated ball's design over its a-priori ranges, every run
    passing, accepted at the default 99 %; the report gets the line, the last line stays the
    design's."""
    import subprocess
    import sys

    from conftest import REPO
    proc = subprocess.run([sys.executable, "-m", "host_sim", "design", "maglev", "-o",
                           str(tmp_path), "--campaign", "1000", "-q"], capture_output=True,
                          text=True, cwd=REPO, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[-1].startswith("design maglev: target met")
    assert ("campaign over the ranges: 1000 of 1000 runs passed, 95% [99.63%, 100.00%]: "
            "accepted") in proc.stdout
    report = (tmp_path / "maglev_design.md").read_text()
    assert "## Campaign over the ranges" in report and "1000 of 1000 runs passed" in report
    assert (tmp_path / "campaign" / "summary.json").exists()
