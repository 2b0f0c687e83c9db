"""host_sim design's verdict: the last line's form, the figures in the plant's units, and a
missed target's causes, dominant first, with what to change."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from conftest import REPO
from host_sim.design.verdict import RunFigures, causes, discrete_margin, last_line, layer_bound

LINE = re.compile(r"^design (\w+): target (met|missed) \(RMS e = ([0-9.e+-]+)( \S+)? (<=|>) "
                  r"([0-9.e+-]+)\), peak \|S\|/S_LIM ([0-9.e+-]+), saturated ([0-9.]+) %, "
                  r"u in \[(\S+), (\S+)\] of \[(\S+), (\S+)\]$")

MM = """name = "mm"
source = "a test plant at millimetre scale"
order = 2
input = {{ name = "force", unit = "N" }}
states = [
  {{ name = "position", unit = "m", region = [-0.01, 0.01] }},
  {{ name = "velocity", unit = "m/s", region = [-0.01, 0.01] }},
]
[dynamics]
f = "-c*x1 - b*x2"
g = "k"
[parameters]
c = {{ nominal = 4.0, range = [2.0, 6.0] }}
b = {{ nominal = 1.0, range = [0.5, 2.0] }}
k = {{ nominal = 2.0, range = [1.0, 3.0] }}
[target]
text = "RMS e <= 0.1 mm"
rms_e_max = 0.0001
[design]
u_max = {u_max}
gamma_f = 2000.0
phi = 0.01
s_lim = 0.1
slew_per_s = 1e5
duration_s = 6.0
transient_s = 2.0
reference = {{ amplitude = [0.005], omega_rad_s = [2.0], phase_rad = [0.0] }}
"""


def _design(tmp_path, text: str) -> subprocess.CompletedProcess:
    (tmp_path / "mm.toml").write_text(text)
    return subprocess.run([sys.executable, "-m", "host_sim", "design", str(tmp_path / "mm.toml"),
                           "-o", str(tmp_path / "out"), "-q"], capture_output=True, text=True,
                          cwd=REPO, timeout=300)


def test_the_last_line_has_the_documented_form_and_the_report_the_units(tmp_path) -> None:
    proc = _design(tmp_path, MM.format(u_max=5.0))
    assert proc.returncode == 0, proc.stderr
    m = LINE.match(proc.stdout.splitlines()[-1])
    assert m, proc.stdout
    assert m.group(1) == "mm" and m.group(2) == "met" and m.group(4) == " m"
    assert float(m.group(3)) <= 1e-4 and m.group(5) == "<="
    assert (m.group(11), m.group(12)) == ("-5", "5")
    assert float(m.group(11)) <= float(m.group(9)) <= float(m.group(10)) <= float(m.group(12))
    summary = json.loads((tmp_path / "out" / "mm_design.json").read_text())
    assert summary["line"] == proc.stdout.splitlines()[-1]
    report = (tmp_path / "out" / "mm_design.md").read_text()
    assert "| RMS e (position) |" in report and " N of [-5, 5] |" in report
    assert "g_estimate.png" in report and (tmp_path / "out" / "g_estimate.png").stat().st_size
    # the gain check's warnings print whatever -q says (this plant's f box is narrow for the
    # gamma_f of 2000 and the S_LIM of 0.1 its [design] asks for, above the rules')
    assert "warning: f.gamma[0] = 2000" in proc.stderr


def test_a_saturated_design_misses_and_says_saturation_dominates(tmp_path) -> None:
    proc = _design(tmp_path, MM.format(u_max=0.002))
    assert proc.returncode == 3, proc.stderr
    lines = proc.stdout.splitlines()
    m = LINE.match(lines[-1])
    assert m and m.group(2) == "missed" and m.group(5) == ">", lines[-1]
    assert float(m.group(8)) > 50.0
    assert (m.group(9), m.group(10)) == ("-0.002", "0.002")
    why = lines.index("why (the dominant cause first):")
    assert lines[why + 1].startswith(
        "  - actuator saturation: u was at a limit of [-0.002, 0.002]")
    summary = json.loads((tmp_path / "out" / "mm_design.json").read_text())
    assert summary["causes"][0].startswith("actuator saturation")
    assert "## Why the target was missed" in (tmp_path / "out" / "mm_design.md").read_text()


def _params(**kw: float) -> dict:
    p = {"order": 2, "ts_s": 0.001, "lambda": 10.0, "k_s": 20.0, "phi": 0.01, "s_lim": 0.1,
         "g_m": 0.05, "actuator": {"u_max": 10.0},
         "g": {"lower": [0.6], "upper": [13.75], "delta": 0.3}}
    p.update(kw)
    return p


def _figures(first: float = 1e-3, last: float = 1e-3, saturated: float = 0.0) -> RunFigures:
    return RunFigures(rms_e=1e-3, peak_s_ratio=0.5, saturated_pct=saturated,
                      slew_limited_pct=0.0, tv_u_per_s=1.0, u_lo=-1.0, u_hi=1.0,
                      rms_e_first_quarter=first, rms_e_last_quarter=last)


def test_the_margin_and_the_layer_bound_follow_their_equations() -> None:
    # Ts k_s times the ratio g / g_hat_min: 0.001 * 20 * 12.5 / 0.3
    assert discrete_margin(_params(), 12.5 / 0.3) == pytest.approx(0.8333333)
    assert layer_bound(_params()) == pytest.approx(0.01)
    assert layer_bound(_params(order=3)) == pytest.approx(0.001)
    assert layer_bound(_params(order=1)) == pytest.approx(0.1)


def test_each_cause_is_named_with_its_remedy() -> None:
    slow = causes(_params(k_s=100.0), _figures(), 0.1, 12.5 / 0.3)
    assert len(slow) == 1 and slow[0].startswith("Ts too slow for k_s: Ts k_s max(g/g_hat_min) "
                                                 "= 4.17 > 1")
    assert "k_s <= 12" in slow[0]
    adapting = causes(_params(), _figures(first=4e-3, last=1e-3), 0.1, 1.0)
    assert len(adapting) == 1 and adapting[0].startswith("adaptation too slow")
    layer = causes(_params(), _figures(), 1e-4, 1.0, "m")
    assert len(layer) == 1 and "S_LIM/lambda^(n-1) = 0.01 m > 0.0001: s_lim <= 0.001" in layer[0]
    first = causes(_params(k_s=100.0), _figures(saturated=40.0), 1e-4, 12.5 / 0.3)
    assert [c.split(":")[0] for c in first] == ["actuator saturation", "Ts too slow for k_s",
                                               "boundary layer too wide for the target"]
    assert causes(_params(), _figures(), 0.1, 1.0)[0].startswith("no single cause stands out")


def test_last_line_prints_the_units_and_the_comparison() -> None:
    fig = _figures()
    assert last_line("x", True, fig, 0.002, "rad", (-3.0, 3.0)) == (
        "design x: target met (RMS e = 0.001 rad <= 0.002), peak |S|/S_LIM 0.5, saturated "
        "0.0 %, u in [-1, 1] of [-3, 3]")
    assert "(RMS e = 0.001 > 0.0005)" in last_line("x", False, fig, 0.0005, "", (-3.0, 3.0))


def test_a_one_way_heater_never_commands_negative_power(tmp_path) -> None:
    """The library's heater has u in [0, 400] W. Its own reference is met inside the range;
    a reference that cools faster than the losses can is not, and the command stays at 0
    (never a negative power) while the verdict names the saturation."""
    text = (REPO / "host_sim" / "plants" / "heater.toml").read_text()
    proc = _design(tmp_path, text)
    assert proc.returncode == 0, proc.stderr
    m = LINE.match(proc.stdout.splitlines()[-1])
    assert m and m.group(2) == "met" and (m.group(11), m.group(12)) == ("0", "400")
    assert float(m.group(9)) >= 0.0
    p = json.loads((tmp_path / "out" / "heater_params.json").read_text())
    assert p["actuator"]["u_min"] == 0.0 and p["u_safe"] == 0.0
    fast = text.replace("amplitude = [5.0], omega_rad_s = [0.2]",
                        "amplitude = [10.0], omega_rad_s = [0.5]")
    assert fast != text
    proc = _design(tmp_path, fast)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    m = LINE.match(proc.stdout.splitlines()[-1])
    assert m and m.group(2) == "missed" and m.group(9) == "0", proc.stdout
    assert "  - actuator saturation: u was at a limit of [0, 400]" in proc.stdout
