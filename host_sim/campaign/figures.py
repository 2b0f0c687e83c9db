"""A campaign's figures: the metrics against each sampled quantity, the failure region, and
the worst runs replayed."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from host_sim.campaign.analysis import sampled_quantities
from host_sim.campaign.draws import setup
from host_sim.sil.params import actuator_range
from host_sim.support.atomic import savefig_atomic


def worst_figure(c: dict[str, Any], replays: list[Any], path: Path) -> None:
    import matplotlib.pyplot as plt
    sc, _, model, _ = setup(c)
    transient = float(sc.transient_s)
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    s_after = [1.0]
    for r, res, _ in replays:
        if res is None:
            continue
        label = f"run {r['run']} ({'passed' if r['passed'] else 'failed'})"
        s_rel = res.col("S") / float(res.params["s_lim"])
        after = res.t >= transient
        s_after.append(float(np.max(np.abs(s_rel[after]))) if np.any(after) else 1.0)
        axes[0].plot(res.t, s_rel, lw=0.8, label=label)
        axes[1].plot(res.t, res.col("u"), lw=0.8, label=label)
    for sign in (1, -1):
        axes[0].axhline(sign * c["criteria"]["s_factor"], color="k", ls="--", lw=0.8,
                        label="criterion" if sign > 0 else None)
    live = [res for _, res, _ in replays if res is not None]
    if live:
        for i, v in enumerate(actuator_range(live[0].params)):
            axes[1].axhline(v, color="k", ls=":", lw=0.8,
                            label="u_min, u_max" if i == 0 else None)
    lim = 1.3 * max(max(s_after), float(c["criteria"]["s_factor"]))
    axes[0].set_ylim(-lim, lim)  # the judged part; the transient may leave the axes
    for ax in axes:
        ax.axvspan(0.0, transient, color="0.9", zorder=0)
    axes[0].text(0.5 * transient, 0.9 * lim, "transient\n(not judged)", ha="center",
                 va="top", fontsize=7)
    axes[0].set_ylabel("S / S_LIM [1]")
    unit = model.spec.input.unit or "1"
    axes[1].set_ylabel(f"u, {model.spec.input.name} [{unit}]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, loc="upper right")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"Campaign {c['name']}: the worst runs, replayed from worst/run-N.toml")
    fig.tight_layout()
    savefig_atomic(fig, path, dpi=90)
    plt.close(fig)


def axis_label(model: Any, q: str) -> str:
    """A sampled quantity's axis label with its unit."""
    if q.startswith("p_"):
        return f"{q[2:]} [{model.spec.parameters[q[2:]].unit or '1'}]"
    if q.startswith("x0_"):
        return f"x{q[3:]}(0) [{model.spec.states[int(q[3:]) - 1].unit or '1'}]"
    return f"{q} [1]"


def metric_figure(c: dict[str, Any], rows: list[dict[str, Any]], model: Any,
                   path: Path) -> None:
    """Histograms of peak |S| / S_LIM and RMS e, and each against each sampled quantity."""
    import matplotlib.pyplot as plt
    qs = sampled_quantities(rows)
    y_unit = model.spec.states[0].unit or "units of y"
    fig, axes = plt.subplots(1 + len(qs), 2, figsize=(10, 3 + 2.2 * len(qs)), squeeze=False)
    peak = np.array([r["peak_S_over_S_LIM"] for r in rows], dtype=float)
    rms = np.array([r["rms_e"] for r in rows], dtype=float)
    passed = np.array([r["passed"] for r in rows])
    axes[0][0].hist(peak[np.isfinite(peak)], bins=30)
    axes[0][0].axvline(c["criteria"]["s_factor"], color="r", ls="--", label="criterion")
    axes[0][0].set_xlabel("peak |S| / S_LIM after the transient [1]")
    axes[0][0].set_ylabel("runs")
    axes[0][0].legend(fontsize=8)
    axes[0][1].hist(rms[np.isfinite(rms)], bins=30)
    if c["criteria"]["tracking_target"]:
        axes[0][1].axvline(model.spec.target.rms_e_max, color="r", ls="--",
                           label=f"{model.name}'s target")
        axes[0][1].legend(fontsize=8)
    axes[0][1].set_xlabel(f"RMS e after the transient [{y_unit}]")
    axes[0][1].set_ylabel("runs")
    for j, q in enumerate(qs, start=1):
        v = np.array([r[q] for r in rows])
        for col, (metric, label) in enumerate(((peak, "peak |S| / S_LIM [1]"),
                                               (rms, f"RMS e [{y_unit}]"))):
            ax = axes[j][col]
            ax.scatter(v[passed], metric[passed], s=4, label="passed")
            if np.any(~passed):
                ax.scatter(v[~passed], metric[~passed], s=6, color="r", label="failed")
            ax.set_xlabel(f"{axis_label(model, q)} (sampled)")
            ax.set_ylabel(label)
    if qs:
        axes[1][0].legend(fontsize=7)
    fig.suptitle(f"Campaign {c['name']}: {int(passed.sum())} of {len(rows)} runs passed")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.4 / fig.get_figheight()))  # title above
    savefig_atomic(fig, path, dpi=90)
    plt.close(fig)


def failure_figure(c: dict[str, Any], rows: list[dict[str, Any]],
                    region: list[dict[str, Any]], model: Any, path: Path) -> None:
    """The failure region: the failed share across each deciding quantity's span, and the
    runs over the two quantities that decide most."""
    import matplotlib.pyplot as plt
    top = region[:4]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for x in top:
        e = np.array(x["edges"])
        lo, hi = e[0], e[-1]
        centre = (0.5 * (e[:-1] + e[1:]) - lo) / (hi - lo) if hi > lo else np.zeros(len(e) - 1)
        share = np.array([np.nan if v is None else v for v in x["failed_share"]])
        axes[0].plot(centre, 100 * share, marker="o",
                     label=axis_label(model, x["quantity"]))
    axes[0].set_xlabel("position in the sampled span (0 = lowest, 1 = highest) [1]")
    axes[0].set_ylabel("failed runs in the bin [%]")
    axes[0].legend(fontsize=7)
    passed = np.array([r["passed"] for r in rows])
    qx = top[0]["quantity"]
    qy = top[1]["quantity"] if len(top) > 1 else "peak_S_over_S_LIM"
    vx = np.array([r[qx] for r in rows], dtype=float)
    vy = np.array([r[qy] for r in rows], dtype=float)
    axes[1].scatter(vx[passed], vy[passed], s=4, label="passed")
    axes[1].scatter(vx[~passed], vy[~passed], s=8, color="r", label="failed")
    for q, span in ((qx, axes[1].axvspan), (qy, axes[1].axhspan)):
        if q.startswith("p_"):  # the a-priori range the controller was designed for
            lo, hi = model.spec.parameters[q[2:]].range
            span(lo, hi, color="0.85", zorder=0,
                 label="designed range" if q == qx or not qx.startswith("p_") else None)
    axes[1].set_xlabel(axis_label(model, qx))
    axes[1].set_ylabel(axis_label(model, qy) if qy != "peak_S_over_S_LIM"
                       else "peak |S| / S_LIM after the transient [1]")
    axes[1].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    fig.suptitle(f"Campaign {c['name']}: where the {int((~passed).sum())} failed runs are")
    fig.tight_layout()
    savefig_atomic(fig, path, dpi=90)
    plt.close(fig)
