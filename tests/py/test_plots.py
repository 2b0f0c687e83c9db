"""The figures say what they show: units on every axis and colour bar, the Fig. N prefix,
legends that match the curves (and say when two coincide), +-Phi, u_max and the true g."""
from __future__ import annotations

import copy

import matplotlib
import pytest

from conftest import PAPER_TRAINING

matplotlib.use("Agg")

from host_sim.design import training, training_figures  # noqa: E402
from host_sim.report import plots
from host_sim.sil.native import SilController  # noqa: E402
from host_sim.sil.runner import run_case  # noqa: E402


@pytest.fixture()
def figures(monkeypatch, tmp_path):
    """Every figure the plot functions save, kept open for inspection."""
    saved = {}

    def keep(fig, path, **_kw) -> None:
        saved[path.name] = fig

    monkeypatch.setattr(plots, "savefig_atomic", keep)
    monkeypatch.setattr(training_figures, "savefig_atomic", keep)
    monkeypatch.setattr(plots.plt, "close", lambda fig: None)
    return saved


@pytest.fixture(scope="module")
def short_runs(paper_scenario_module):
    sc = copy.deepcopy(paper_scenario_module)
    sc.duration_s = 0.6
    for name in ("pulse_fixed", "pulse_fixed_sw", "pulse_step_adapt_sw"):
        sc.case(name).pulses = [{"start_s": 0.2, "end_s": 0.5, "amplitude": 60.0,
                                 "rise_s": 0.0 if "step" in name else 0.05}]
    return {c.name: run_case(sc, c, SilController) for c in sc.cases}


@pytest.fixture(scope="module")
def paper_scenario_module():
    from conftest import PAPER_SCENARIO
    from host_sim.sil import scenario
    return scenario.load(PAPER_SCENARIO)


def _every_axis_has_units(fig) -> None:
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            assert "[" in ax.get_ylabel(), "a colour bar without units"
            continue
        assert "[" in ax.get_ylabel(), f"y axis '{ax.get_ylabel()}' without units"
        if ax.get_xlabel():
            assert "[" in ax.get_xlabel()


def test_training_figures(figures, tmp_path) -> None:
    tr = training.train(training.load_training_file(PAPER_TRAINING), PAPER_TRAINING)
    training_figures.fig_training(tr, tmp_path)
    for name in ("fig1_training_data.png", "fig2_learned_data.png"):
        fig = figures[name]
        assert fig._suptitle.get_text().startswith(f"Fig. {name[3]}:")
        _every_axis_has_units(fig)
        bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
        assert len(bars) == 1 and "[m/s²]" in bars[0].get_ylabel()
    # one colour map for one quantity: f is viridis in both panels of Fig. 1
    f1 = figures["fig1_training_data.png"]
    cmaps = {c.get_cmap().name for ax in f1.axes for c in ax.collections
             if c.get_array() is not None}
    assert cmaps == {"viridis"}


def test_fig3_says_when_two_cases_coincide_and_draws_phi(figures, short_runs, tmp_path) -> None:
    runs = [short_runs[n] for n in ("fixed", "adapt", "adapt_sw")]
    plots.fig_tracking(runs, tmp_path)
    fig = figures["fig3_error_metric_tracking.png"]
    _every_axis_has_units(fig)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("identical to: Adaptation (17)" in lab for lab in labels)
    assert "±Phi" in labels and "±S_LIM" in labels
    styles = {line.get_linestyle() for line in fig.axes[0].get_lines()[:3]}
    assert len(styles) == 3  # coinciding curves are still told apart


def test_fig4_marks_the_true_g_and_does_not_claim_convergence(figures, short_runs,
                                                              tmp_path) -> None:
    runs = [short_runs[n] for n in ("fixed", "adapt", "adapt_sw")]
    plots.fig_control(runs, tmp_path)
    fig = figures["fig4_control_parameters.png"]
    _every_axis_has_units(fig)
    title = fig.axes[0].get_title()
    assert title.startswith("Fig. 4:") and "not converging" in title
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "true g = k/m = 10" in labels


def test_fig5_title_matches_the_plot_and_marks_u_max(figures, short_runs, tmp_path) -> None:
    import numpy as np
    runs = [short_runs[n] for n in ("pulse_fixed", "pulse_fixed_sw", "pulse_step_adapt_sw")]
    plots.fig_pulse(runs, tmp_path, (0.1, 0.6))
    fig = figures["fig5_disturbance_pulse.png"]
    _every_axis_has_units(fig)
    title = fig.axes[0].get_title()
    assert title.startswith("Fig. 5:")
    peak = max(float(np.max(np.abs(r.col("S")[(r.t >= 0.1) & (r.t <= 0.6)])))
               for r in runs if r.params["switching"])
    assert f"reaches {peak / 0.1:.2f} S_LIM" in title
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "±u_max" in labels
    assert not any(ax.get_legend() for ax in fig.axes)  # the legend is off the data


def test_fig6_and_fig7(figures, short_runs, tmp_path) -> None:
    """Fig. 6 compares the switching modes with a zoom; Fig. 7 the anti-windup policies."""
    paper = short_runs["pulse_fixed_sw"]
    plots.fig_modes(paper, paper, tmp_path, (0.1, 0.6))
    fig = figures["fig6_switching_modes.png"]
    assert fig.axes[0].get_title().startswith("Fig. 6:")
    assert len(fig.axes[0].child_axes) == 1 and len(fig.axes[1].child_axes) == 1  # zooms
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "±S_LIM" in labels and "±u_max" in labels
    _every_axis_has_units(fig)
    plots.fig_policies([paper], tmp_path, (0.1, 0.6))
    fig = figures["fig7_antiwindup_policies.png"]
    assert fig.axes[0].get_title().startswith("Fig. 7:")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(lab.startswith("antiwindup = freeze (") for lab in labels)
    _every_axis_has_units(fig)
