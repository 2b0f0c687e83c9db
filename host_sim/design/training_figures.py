"""Figs. 1-2 of the paper: the training data of the f network and what it learned."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from host_sim.design.training import TrainingResult
from host_sim.report.plots import UNIT_F, plt  # plt with the Agg backend set
from host_sim.support.atomic import savefig_atomic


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
        ax.set_xlabel("x [m]")
        ax.set_ylabel("x' [m/s]")
        ax.set_zlabel(f"f [{UNIT_F}]")
        ax2 = fig.add_subplot(1, 2, 2)
        # one colour map for one quantity: f in viridis, the fitting error in coolwarm
        data = name.startswith("fig1")
        shown = z if data else z - tr.f_train
        cs = ax2.contourf(xs, vs, shown, levels=20, cmap="viridis" if data else "coolwarm")
        cb = fig.colorbar(cs, ax=ax2)
        cb.set_label(f"f [{UNIT_F}]" if data else f"fit - data [{UNIT_F}]")
        ax2.set_xlabel("x [m]")
        ax2.set_ylabel("x' [m/s]")
        ax2.set_title("f(x, x')" if data else "fitting error (fit - data)")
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
