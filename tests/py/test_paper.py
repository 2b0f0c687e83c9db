"""The paper's claims 1-4 (Section 4, Figs. 3-4) as inequalities with margins, end to end.

Runs the main job (training, six SIL cases, figures, metrics) into a temporary folder.
Margins are chosen against the measured values (docs/paper.md's table) so that the test fails when a
claim stops holding, not when the fourth digit moves.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from host_sim.paper.reproduce import MARK, partial_dir, reproduce


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    """One run, over what an earlier interrupted run left: its OUT.partial folder and a
    <case>.partial.csv in OUT (from before runs were staged)."""
    out = tmp_path_factory.mktemp("paper")
    left = partial_dir(out)
    left.mkdir()
    (left / MARK).write_text("an incomplete run\n")
    (left / "fixed.csv").write_text("old\n")
    (out / "adapt.partial.csv").write_text("old\n")
    rep = reproduce(out, progress=False)
    rep["out"] = out
    return rep


def test_claim_1_2_adaptation_improves_convergence(report) -> None:
    """RMS S with adaptation is under half the fixed network's (measured: about a quarter)."""
    c = report["cases"]
    assert c["adapt"]["rms_S"] < 0.5 * c["fixed"]["rms_S"]
    assert c["adapt_sw"]["rms_S"] < 0.5 * c["fixed"]["rms_S"]
    assert c["adapt"]["rms_e"] < 0.5 * c["fixed"]["rms_e"]


def test_claim_3_switching_holds_s_at_s_lim(report) -> None:
    """Under the pulse |S| is held at S_LIM with switching and runs far past it without."""
    s_lim = report["s_lim"]
    without, with_sw = report["cases"]["pulse_fixed"], report["cases"]["pulse_fixed_sw"]
    assert without["pulse_median_abs_S"] > 2.5 * s_lim
    assert abs(with_sw["pulse_median_abs_S"] - s_lim) < 0.2 * s_lim
    assert with_sw["pulse_peak_abs_S"] < 2.0 * s_lim
    assert with_sw["counters"]["switching_steps"] > 100
    assert without["counters"]["switching_steps"] == 0


def test_claim_4_g_estimate_moves(report) -> None:
    """The g estimate leaves its initial value (where it goes is reported, not judged)."""
    adapt = report["cases"]["adapt"]
    assert abs(adapt["theta_g_final"][0] - adapt["theta_g_initial"][0]) > 0.1
    assert report["cases"]["fixed"]["theta_g_final"] == report["cases"]["fixed"]["theta_g_initial"]


def test_estimates_stay_in_their_boxes(report) -> None:
    """No Omega_delta clamp was needed in the paper cases (the design check holds)."""
    for name, m in report["cases"].items():
        if name != "pulse_step_adapt_sw":
            assert m["counters"]["clamps_f"] == 0, name
        assert m["counters"]["rejected_nonfinite"] == 0


def test_outputs_are_written(report) -> None:
    """Figures, metrics and per-case CSVs exist; the report's own claim check agrees."""
    out: Path = report["out"]
    for f in ("fig1_training_data.png", "fig2_learned_data.png", "fig3_error_metric_tracking.png",
              "fig4_control_parameters.png", "fig5_disturbance_pulse.png", "metrics.md",
              "metrics.json", "params.json", "adapt.csv", "adapt_inputs.csv", "adapt_params.json"):
        assert (out / f).stat().st_size > 0, f
    saved = json.loads((out / "metrics.json").read_text())
    assert all(c["holds"] for c in saved["claims"].values())
    assert "| fixed |" in (out / "metrics.md").read_text()


def test_a_complete_run_is_moved_into_place_whole(report) -> None:
    """The run was written beside OUT and moved in when complete: no OUT.partial is left,
    nor an earlier run's partial case, and metrics.json names the files where they are."""
    out: Path = report["out"]
    assert not partial_dir(out).exists()
    assert not (out / "adapt.partial.csv").exists()
    assert not (out / MARK).exists()
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["params"] == str(out / "params.json")
    assert all(Path(f).parent == out and Path(f).is_file() for f in saved["figures"])


def test_the_discrete_switching_action_measures_better(report) -> None:
    """Issue 9: the pulse with switching in both modes; the discrete action keeps
    |S| <= 1.1 S_LIM with far less chatter, the paper's relay stays as it was."""
    s_lim = report["s_lim"]
    paper, discrete = report["switching_modes"]["paper"], report["switching_modes"]["discrete"]
    assert paper["switching_mode"] == "paper" and discrete["switching_mode"] == "discrete"
    assert paper["peak_abs_S_after_transient"] / s_lim == pytest.approx(1.459, abs=0.01)
    assert discrete["peak_abs_S_after_transient"] / s_lim <= 1.1
    assert discrete["steps_above_s_lim"] <= paper["steps_above_s_lim"]
    assert discrete["tv_u_per_s"] < 0.01 * paper["tv_u_per_s"]
    assert discrete["u_sw_sign_changes_pct"] < 0.1 * paper["u_sw_sign_changes_pct"]
    md = (Path(report["out"]) / "metrics.md").read_text()
    for mode, m in (("paper", paper), ("discrete", discrete)):
        line = (f"pulse_fixed_sw[{mode}]: peak |S| / S_LIM = "
                f"{m['peak_abs_S_after_transient'] / s_lim:.3f}, steps above S_LIM = "
                f"{m['steps_above_s_lim']}, TV(u) = {m['tv_u_per_s']:.1f} per s, "
                f"u_sw sign changes = {m['u_sw_sign_changes_pct']:.1f} %")
        assert line in md.splitlines()
    assert (Path(report["out"]) / "fig6_switching_modes.png").exists()


def test_the_nominal_cases_are_the_same_in_both_modes(paper_scenario, paper_params) -> None:
    """|S| never reaches the discrete action's aim in the nominal run: not worse, identical."""
    import copy

    import numpy as np

    from host_sim.sil.native import SilController
    from host_sim.sil.runner import run_case
    runs = {}
    for mode in ("paper", "discrete"):
        p = copy.deepcopy(paper_params)
        p["switching_mode"] = mode
        runs[mode] = run_case(paper_scenario, paper_scenario.case("adapt_sw"), SilController,
                              params=p)
    assert np.array_equal(runs["paper"].record, runs["discrete"].record)
