"""Figures of closed-loop runs: the paper's Figs. 3-4, the disturbance pulse (Fig. 5), the
switching modes (Fig. 6), the anti-windup policies (Fig. 7) and one run's figure; the shared
limit lines and legends (the training figures, Figs. 1-2, are host_sim.design.training_figures)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from host_sim.sil.runner import RunResult  # noqa: E402
from host_sim.support.atomic import savefig_atomic  # noqa: E402

# Units of the paper's plant (33): x in m, u a force in N (k = 1), so f and g u are
# accelerations and S = e' + lambda e is a velocity.
UNIT_S = "m/s"
UNIT_U = "N"
UNIT_F = "m/s²"
UNIT_G = "1/kg"  # g = k/m: m/s² per N
STYLES = ("-", "--", ":", "-.")


@dataclass(frozen=True)
class SignalNames:
    """A plant's own names and units for one run's figure (default: the paper's plant)."""

    y: str = "x1"
    y_unit: str = "m"
    u: str = "u"
    u_unit: str = UNIT_U
    s_unit: str = UNIT_S


def _bracket(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def draw_s_lim(ax, s_lim: float, phi: float | None = None) -> None:
    """The dashed +-S_LIM lines of every S plot (and dotted +-Phi where phi is given)."""
    for i, v in enumerate((s_lim, -s_lim)):
        ax.axhline(v, color="k", ls="--", lw=0.7, label="±S_LIM" if i == 0 else None)
    if phi is not None:
        for i, v in enumerate((phi, -phi)):
            ax.axhline(v, color="0.4", ls=":", lw=0.8, label="±Phi" if i == 0 else None)


def draw_u_max(ax, u_max: float) -> None:
    """The dashed red +-u_max lines of every command plot."""
    for i, v in enumerate((u_max, -u_max)):
        ax.axhline(v, color="r", ls="--", lw=0.7, label="±u_max" if i == 0 else None)


def _save(fig, out: Path, name: str, dpi: int = 110) -> Path:
    """Write the figure (atomically) and close it."""
    p = out / name
    savefig_atomic(fig, p, dpi=dpi)
    plt.close(fig)
    return p


def _legend_below(fig, axes, ncol: int = 3) -> None:
    """One legend for the figure, below the plots (off the data), from every axis's lines."""
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    rows = -(-len(labels) // ncol)
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0.0, 0.025 * rows + 0.01, 1.0, 1.0))


def _labels(runs: Sequence[RunResult], column: str) -> list[str]:
    """Legend labels; a run whose column equals an earlier run's says so, since its curve
    lies under the other's."""
    out = []
    for i, r in enumerate(runs):
        same = [q.title for q in runs[:i] if np.array_equal(q.col(column), r.col(column))]
        out.append(f"{r.title} (identical to: {same[0]})" if same else r.title)
    return out


def fig_tracking(runs: Sequence[RunResult], out: Path) -> Path:
    """Fig. 3: error metric S (top), position and velocity tracking (middle, bottom)."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    s_lim = float(runs[0].params["s_lim"])
    labels = _labels(runs, "S")
    for r, label, ls in zip(runs, labels, STYLES):
        axes[0].plot(r.t, r.col("S"), lw=0.9, ls=ls, label=label)
        axes[1].plot(r.t, r.x[:, 0] - r.yd[:, 0], lw=0.9, ls=ls, label=label)
        axes[2].plot(r.t, r.x[:, 1] - r.yd[:, 1], lw=0.9, ls=ls, label=label)
    draw_s_lim(axes[0], s_lim, float(runs[0].params["phi"]))
    axes[0].set_ylim(-0.12, 0.12)
    axes[0].set_ylabel(f"S [{UNIT_S}]")
    axes[0].set_title("Fig. 3: error metric (top) and tracking errors (middle, bottom)")
    axes[1].set_ylabel("x - y_d [m]")
    axes[2].set_ylabel("x' - y_d' [m/s]")
    axes[2].set_xlabel("t [s]")
    _legend_below(fig, axes[:1], ncol=2)
    return _save(fig, out, "fig3_error_metric_tracking.png")


def fig_control(runs: Sequence[RunResult], out: Path) -> Path:
    """Fig. 4: control components (top), f estimates (middle), g estimate (bottom)."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    main = runs[-1]
    axes[0].plot(main.t, main.col("u_c"), lw=0.9, label="u_c (18)")
    axes[0].plot(main.t, main.col("u_sw"), lw=0.9, label="u_sw (19), as applied")
    axes[0].plot(main.t, main.col("u"), lw=0.6, ls=":", label="u applied (after limits)")
    axes[0].set_ylabel(f"u [{UNIT_U}]")
    axes[0].set_title(f"Fig. 4: control components ({main.title.lower()})\nand the "
                      "estimates: bounded, not converging to the true values")
    axes[0].legend(fontsize=8, loc="upper right", ncol=3)
    th = main.theta("f")
    for i in range(th.shape[1]):
        axes[1].plot(main.t, th[:, i], lw=0.9)
    axes[1].set_ylabel(f"theta_f [{UNIT_F}]")
    for r, label, ls in zip(runs, _labels(runs, "theta_g_0"), STYLES):
        axes[2].plot(r.t, r.theta("g")[:, 0], lw=0.9, ls=ls, label=label)
    g_true = main.extra.get("g_true")
    if g_true is not None:
        axes[2].axhline(g_true, color="r", lw=0.9, ls="--", label=f"true g = k/m = {g_true:g}")
        axes[2].set_yscale("log")
    axes[1].set_title("theta_f: the 8 weights and the bias", fontsize=9)
    axes[2].set_ylabel(f"theta_g [{UNIT_G}]")
    axes[2].set_xlabel("t [s]")
    _legend_below(fig, axes[2:], ncol=2)
    return _save(fig, out, "fig4_control_parameters.png")


def fig_pulse(runs: Sequence[RunResult], out: Path, window: tuple[float, float]) -> Path:
    """|S| against S_LIM through the disturbance pulse, with and without switching."""
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    s_lim = float(runs[0].params["s_lim"])
    u_max = float(runs[0].params["actuator"]["u_max"])
    peaks = []
    for r, ls in zip(runs, STYLES):
        m = (r.t >= window[0]) & (r.t <= window[1])
        axes[0].plot(r.t[m], r.col("S")[m], lw=0.9, ls=ls, label=r.title)
        axes[1].plot(r.t[m], r.col("u")[m], lw=0.7, ls=ls, label=r.title)
        if r.params["switching"]:
            peaks.append(float(np.max(np.abs(r.col("S")[m]))))
    draw_s_lim(axes[0], s_lim)
    draw_u_max(axes[1], u_max)
    axes[0].set_ylabel(f"S [{UNIT_S}]")
    peak = f"; with switching |S| reaches {max(peaks) / s_lim:.2f} S_LIM" if peaks else ""
    axes[0].set_title("Fig. 5: a disturbance pulse far beyond D: without switching |S| runs "
                      f"away{peak}")
    axes[1].set_ylabel(f"u applied [{UNIT_U}]")
    axes[1].set_xlabel("t [s]")
    _legend_below(fig, axes, ncol=3)
    return _save(fig, out, "fig5_disturbance_pulse.png")


def fig_single(r: RunResult, out: Path, names: SignalNames | None = None) -> Path:
    """Overview of one run: S, tracking, control, estimates, in the plant's names and units."""
    nm = names or SignalNames()
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    s_lim = float(r.params["s_lim"])
    axes[0].plot(r.t, r.col("S"), lw=0.9, label="S")
    draw_s_lim(axes[0], s_lim)
    axes[0].set_ylabel(f"S{_bracket(nm.s_unit)}")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[0].set_title(f"{r.scenario} / {r.case}: {r.title}")
    axes[1].plot(r.t, r.x[:, 0], lw=0.9, label=nm.y)
    axes[1].plot(r.t, r.yd[:, 0], lw=0.9, ls="--", label="y_d")
    axes[1].set_ylabel(f"{nm.y}{_bracket(nm.y_unit)}")
    axes[1].legend(fontsize=8)
    axes[2].plot(r.t, r.col("u"), lw=0.9, label=nm.u)
    axes[2].plot(r.t, r.col("u_sw"), lw=0.7, label="u_sw")
    axes[2].set_ylabel(f"{nm.u}{_bracket(nm.u_unit)}")
    axes[2].legend(fontsize=8)
    for i in range(r.theta("g").shape[1]):
        axes[3].plot(r.t, r.theta("g")[:, i], lw=0.9)
    axes[3].set_ylabel("theta_g")
    axes[3].set_xlabel("t [s]")
    fig.tight_layout()
    p = out / f"{r.case}.png"
    savefig_atomic(fig, p, dpi=100)
    plt.close(fig)
    return p


def fig_modes(paper: RunResult, discrete: RunResult, out: Path,
              window: tuple[float, float]) -> Path:
    """Fig. 6: S and u through the pulse with the paper's relay and with the discrete action,
    a zoom on the chatter in each panel, +-S_LIM and +-u_max marked."""
    fig, axes = plt.subplots(2, 1, figsize=(11, 8), sharex=True)
    s_lim = float(paper.params["s_lim"])
    u_max = float(paper.params["actuator"]["u_max"])
    mid = 0.5 * (window[0] + window[1])
    zoom = (mid - 0.02, mid + 0.02)
    for ax, col, unit in ((axes[0], "S", UNIT_S), (axes[1], "u", UNIT_U)):
        inset = ax.inset_axes((0.64, 0.08, 0.34, 0.4))
        for r, label, ls, color in ((paper, "paper: relay of (16)/(19)", "-", "C1"),
                                    (discrete, "discrete: one-period reaching action", "-",
                                     "C0")):
            m = (r.t >= window[0]) & (r.t <= window[1])
            z = (r.t >= zoom[0]) & (r.t <= zoom[1])
            ax.plot(r.t[m], r.col(col)[m], lw=0.8, ls=ls, color=color, label=label)
            inset.plot(r.t[z] * 1e3, r.col(col)[z], lw=0.8, color=color, marker=".", ms=2)
        limit = s_lim if col == "S" else u_max
        name = "±S_LIM" if col == "S" else "±u_max"
        for i, v in enumerate((limit, -limit)):
            ax.axhline(v, color="k" if col == "S" else "r", ls="--", lw=0.7,
                       label=name if i == 0 else None)
            inset.axhline(v, color="k" if col == "S" else "r", ls="--", lw=0.6)
        inset.set_title(f"zoom, {zoom[1] - zoom[0]:.2f} s", fontsize=7)
        inset.set_xlabel("t [ms]", fontsize=7)
        inset.tick_params(labelsize=6)
        ax.set_ylabel(f"{'S' if col == 'S' else 'u applied'} [{unit}]")
    mp = discrete.extra.get("pulse_plateau_s", window)
    peaks = [float(np.max(np.abs(r.col("S")[(r.t >= mp[0]) & (r.t < mp[1])]))) / s_lim
             for r in (paper, discrete)]
    axes[0].set_title(f"Fig. 6: the switching term at 1 kHz: peak |S| = {peaks[0]:.2f} S_LIM "
                      f"with the paper's relay, {peaks[1]:.2f} S_LIM with the discrete action")
    axes[1].set_xlabel("t [s]")
    _legend_below(fig, axes, ncol=3)
    return _save(fig, out, "fig6_switching_modes.png")


def fig_policies(runs: Sequence[RunResult], out: Path, window: tuple[float, float]) -> Path:
    """Fig. 7: S, u and theta_g through the pulse under each anti-windup policy."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    s_lim = float(runs[0].params["s_lim"])
    for r, ls in zip(runs, STYLES):
        m = (r.t >= window[0]) & (r.t <= window[1])
        policy = r.params["actuator"].get("antiwindup", "freeze")
        frozen = int(r.counters["frozen_steps"])
        label = f"antiwindup = {policy} ({frozen} periods held)"
        axes[0].plot(r.t[m], r.col("S")[m], lw=0.9, ls=ls, label=label)
        axes[1].plot(r.t[m], r.col("u")[m], lw=0.8, ls=ls)
        axes[2].plot(r.t[m], r.theta("g")[m, 0], lw=0.9, ls=ls)
    draw_s_lim(axes[0], s_lim)
    u_max = float(runs[0].params["actuator"]["u_max"])
    draw_u_max(axes[1], u_max)
    axes[0].set_ylabel(f"S [{UNIT_S}]")
    axes[1].set_ylabel(f"u applied [{UNIT_U}]")
    axes[2].set_ylabel(f"theta_g [{UNIT_G}]")
    axes[2].set_xlabel("t [s]")
    axes[0].set_title("Fig. 7: the adaptation through a saturation the relay causes, under "
                      f"each anti-windup policy\n({runs[0].title.lower()})")
    _legend_below(fig, axes, ncol=2)
    return _save(fig, out, "fig7_antiwindup_policies.png")
