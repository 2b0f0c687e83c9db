"""Figures in the spirit of the paper's Figs. 1-4, plus the disturbance-pulse figure."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .atomic import savefig_atomic  # noqa: E402
from .rbf_train import TrainingResult  # noqa: E402
from .runner import RunResult  # noqa: E402


def draw_s_lim(ax, s_lim: float) -> None:
    """The dashed +-S_LIM lines of every S plot."""
    for v in (s_lim, -s_lim):
        ax.axhline(v, color="k", ls="--", lw=0.7)


def fig_training(tr: TrainingResult, out: Path) -> list[Path]:
    """Fig. 1 (training data) and Fig. 2 (learned data, with the fitting error)."""
    xs, vs = np.meshgrid(tr.grid_axes[0], tr.grid_axes[1], indexing="ij")
    paths = []
    for name, title, z in (("fig1_training_data.png", "Fig. 1: training data for the RBF "
                            "(initial model (34))", tr.f_train),
                           ("fig2_learned_data.png", "Fig. 2: learned data of the RBF "
                            f"(RMS error {tr.rms_error:.3f}, max {tr.max_error:.3f})", tr.f_fit)):
        fig = plt.figure(figsize=(11, 4.5))
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        ax.plot_surface(xs, vs, z, cmap="viridis", linewidth=0)
        ax.set_xlabel("x")
        ax.set_ylabel("x'")
        ax.set_zlabel("f")
        ax2 = fig.add_subplot(1, 2, 2)
        shown = z if name.startswith("fig1") else z - tr.f_train
        cs = ax2.contourf(xs, vs, shown, levels=20, cmap="coolwarm")
        fig.colorbar(cs, ax=ax2)
        ax2.set_xlabel("x")
        ax2.set_ylabel("x'")
        ax2.set_title("f(x, x')" if name.startswith("fig1") else "fitting error (fit - data)")
        if name.startswith("fig2"):
            c = np.array(tr.params["f"]["centres"])
            ax2.plot(c[:, 0], c[:, 1], "k+", ms=10, label="centres")
            ax2.legend(loc="upper right")
        fig.suptitle(title)
        fig.tight_layout()
        p = out / name
        savefig_atomic(fig, p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def fig_tracking(runs: Sequence[RunResult], out: Path) -> Path:
    """Fig. 3: error metric S (top), position and velocity tracking (middle, bottom)."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    s_lim = float(runs[0].params["s_lim"])
    for r in runs:
        axes[0].plot(r.t, r.col("S"), lw=0.9, label=r.title)
        axes[1].plot(r.t, r.x[:, 0] - r.yd[:, 0], lw=0.9, label=r.title)
        axes[2].plot(r.t, r.x[:, 1] - r.yd[:, 1], lw=0.9, label=r.title)
    draw_s_lim(axes[0], s_lim)
    axes[0].set_ylim(-0.12, 0.12)
    axes[0].set_ylabel("S")
    axes[0].set_title("Fig. 3: error metric (top) and tracking errors (middle, bottom); "
                      "dashed: +-S_LIM")
    axes[1].set_ylabel("x - y_d")
    axes[2].set_ylabel("x' - y_d'")
    axes[2].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    p = out / "fig3_error_metric_tracking.png"
    savefig_atomic(fig, p, dpi=110)
    plt.close(fig)
    return p


def fig_control(runs: Sequence[RunResult], out: Path) -> Path:
    """Fig. 4: control components (top), f estimates (middle), g estimate (bottom)."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    main = runs[-1]
    axes[0].plot(main.t, main.col("u_c"), lw=0.9, label="u_c (18)")
    axes[0].plot(main.t, main.col("u_sw"), lw=0.9, label="u_sw (19), as applied")
    axes[0].plot(main.t, main.col("u"), lw=0.6, ls=":", label="u applied (after limits)")
    axes[0].set_ylabel("u")
    axes[0].set_title(f"Fig. 4: control signal components ({main.title}) and parameter "
                      "convergence")
    axes[0].legend(fontsize=8)
    th = main.theta("f")
    for i in range(th.shape[1]):
        axes[1].plot(main.t, th[:, i], lw=0.9)
    axes[1].set_ylabel("theta_f")
    for r in runs:
        axes[2].plot(r.t, r.theta("g")[:, 0], lw=0.9, label=r.title)
    axes[2].set_ylabel("theta_g (g = k/m)")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    p = out / "fig4_control_parameters.png"
    savefig_atomic(fig, p, dpi=110)
    plt.close(fig)
    return p


def fig_pulse(runs: Sequence[RunResult], out: Path, window: tuple[float, float]) -> Path:
    """|S| against S_LIM through the disturbance pulse, with and without switching."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    s_lim = float(runs[0].params["s_lim"])
    for r in runs:
        m = (r.t >= window[0]) & (r.t <= window[1])
        axes[0].plot(r.t[m], r.col("S")[m], lw=0.9, label=r.title)
        axes[1].plot(r.t[m], r.col("u")[m], lw=0.7, label=r.title)
    draw_s_lim(axes[0], s_lim)
    axes[0].set_ylabel("S")
    axes[0].set_title("Disturbance pulse beyond D: the switching term holds |S| at S_LIM")
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("u applied")
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    p = out / "fig5_disturbance_pulse.png"
    savefig_atomic(fig, p, dpi=110)
    plt.close(fig)
    return p


def fig_single(r: RunResult, out: Path) -> Path:
    """Overview of one run: S, tracking, control, estimates."""
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    s_lim = float(r.params["s_lim"])
    axes[0].plot(r.t, r.col("S"), lw=0.9)
    draw_s_lim(axes[0], s_lim)
    axes[0].set_ylabel("S")
    axes[0].set_title(f"{r.scenario} / {r.case}: {r.title}")
    axes[1].plot(r.t, r.x[:, 0], lw=0.9, label="x1")
    axes[1].plot(r.t, r.yd[:, 0], lw=0.9, ls="--", label="y_d")
    axes[1].legend(fontsize=8)
    axes[2].plot(r.t, r.col("u"), lw=0.9, label="u")
    axes[2].plot(r.t, r.col("u_sw"), lw=0.7, label="u_sw")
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
