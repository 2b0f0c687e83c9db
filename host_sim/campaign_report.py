"""A campaign's report: the success rate and its exact bound, figures, the failure region,
and the worst runs saved as scenarios that `host_sim run`, `ctl_replay` and `make hil` replay.
"""
from __future__ import annotations

import copy
import json
import math
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import output_dir, write_text_atomic
from .campaign import _setup


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) two-sided interval of a success rate k / n."""
    from scipy.stats import beta
    a = 1.0 - level
    lo = float(beta.ppf(a / 2, k, n - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(1 - a / 2, k + 1, n - k)) if k < n else 1.0
    return lo, hi



def replay_scenario(c: dict[str, Any], row: dict[str, Any], path: Path) -> None:
    """A scenario that `host_sim run` replays run row exactly (the scenario's, with the
    run's parameters, initial state, disturbance scale and noise seed)."""
    sc_src = tomllib.loads(Path(c["scenario"]).read_text(encoding="utf-8"))
    sc = copy.deepcopy(sc_src)
    base = Path(c["scenario"]).parent
    sc["params"] = c["params"] or str((base / sc["params"]).resolve())
    plant = sc["plant"]
    rel = base / plant["file"]
    plant["file"] = str(rel.resolve()) if rel.exists() else plant["file"]
    plant["parameters"] = {k[2:]: v for k, v in row.items() if k.startswith("p_")}
    plant["x0"] = [row[k] for k in sorted(k for k in row if k.startswith("x0_"))]
    dist = sc.get("disturbance", {})
    s = row["dist_scale"]
    if "bias" in dist:
        dist["bias"] = dist["bias"] * s
    if "sine_amplitude" in dist:
        dist["sine_amplitude"] = [a * s for a in dist["sine_amplitude"]]
    dist["seed"] = int(row["noise_seed"])
    if c["sampling"]["measurement_noise"] is not None:
        dist["measurement_noise"] = [float(w) for w in c["sampling"]["measurement_noise"]]
    sc["disturbance"] = dist
    ref_scale = float(row.get("reference_scale", 1.0))
    if ref_scale != 1.0 and "amplitude" in sc.get("reference", {}):
        sc["reference"]["amplitude"] = [a * ref_scale for a in sc["reference"]["amplitude"]]
    if c["duration_s"] is not None:
        sc["duration_s"] = c["duration_s"]
    if c["transient_s"] is not None:
        sc["transient_s"] = c["transient_s"]
    cases = [dict(x) for x in sc.get("cases", []) if x.get("name") == c["case"]]
    for x in cases:
        x["pulses"] = [{**q, "amplitude": q["amplitude"] * s} for q in x.get("pulses", [])]
    sc["cases"] = cases
    write_text_atomic(path, _toml(sc))


def _toml(d: dict[str, Any]) -> str:
    """The little TOML a scenario needs (tables, arrays of tables, inline values)."""
    def val(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        raise TypeError(f"cannot write {v!r} as TOML")
    lines = [f"{k} = {val(v)}" for k, v in d.items() if not isinstance(v, (dict, list))
             or (isinstance(v, list) and not (v and isinstance(v[0], dict)))]
    for k, v in d.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{a} = {val(b)}" for a, b in v.items()]
    for k, v in d.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines += ["", f"[[{k}]]"] + [f"{a} = {val(b)}" for a, b in item.items()]
    return "\n".join(lines) + "\n"


def _badness(r: dict[str, Any]) -> tuple[int, float]:
    """Sort key, worst first: diverged (NaN peak) runs, then failed, then by peak |S|."""
    peak = r["peak_S_over_S_LIM"]
    if not math.isfinite(peak):
        return (0, 0.0)
    return (1 if not r["passed"] else 2, -peak)


def replay_worst(c: dict[str, Any], out: Path, worst: list[dict[str, Any]]) -> list[Any]:
    """Replay the worst runs from their saved scenarios with the one-run SIL: their
    trajectories for the report (the campaign itself keeps none), and a check that each
    replay gives the campaign's peak |S|."""
    from . import scenario
    from .runner import run_case
    from .sil import SilController
    results: list[tuple[dict[str, Any], Any, float]] = []
    for r in worst:
        sc = scenario.load(out / "worst" / f"run-{r['run']:06d}.toml")
        try:
            res = run_case(sc, sc.case(c["case"]), SilController)
        except FloatingPointError:  # the plant diverged: the campaign's NaN peak
            results.append((r, None, math.nan))
            continue
        after = res.t >= sc.transient_s
        peak = (float(np.max(np.abs(res.col("S")[after]))) / float(res.params["s_lim"])
                if np.any(after) else 0.0)
        results.append((r, res, peak))
    return results


def _worst_figure(c: dict[str, Any], replays: list[Any], path: Path) -> None:
    import matplotlib.pyplot as plt

    from .atomic import savefig_atomic
    sc, _, model, _ = _setup(c)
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
        u_max = float(live[0].params["actuator"]["u_max"])
        for sign in (1, -1):
            axes[1].axhline(sign * u_max, color="k", ls=":", lw=0.8,
                            label="u_max" if sign > 0 else None)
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


def _label(model: Any, q: str) -> str:
    """A sampled quantity's axis label with its unit."""
    if q.startswith("p_"):
        return f"{q[2:]} [{model.spec.parameters[q[2:]].unit or '1'}]"
    if q.startswith("x0_"):
        return f"x{q[3:]}(0) [{model.spec.states[int(q[3:]) - 1].unit or '1'}]"
    return f"{q} [1]"


def sampled_quantities(rows: list[dict[str, Any]]) -> list[str]:
    """The columns of the draw that vary from run to run: parameters, initial states, the
    disturbance and reference scales (the fixed ones say nothing)."""
    keys = [k for k in (rows[0] if rows else {}) if k.startswith(("p_", "x0_"))
            or k in ("dist_scale", "reference_scale")]
    return [k for k in keys if len({r[k] for r in rows}) > 1]


def failure_region(rows: list[dict[str, Any]], bins: int = 5) -> list[dict[str, Any]]:
    """Where the failed runs are, per sampled quantity: its sampled span, the spans of the
    failed and of the passed runs, the share of failed runs in each of `bins` equal bins of
    the sampled span, and how well the quantity separates failed from passed runs
    (_separation). Sorted by that, largest first: the quantity whose value decides failure
    comes first. Empty if no run failed."""
    failed = [r for r in rows if not r["passed"]]
    if not failed:
        return []
    out = []
    for q in sampled_quantities(rows):
        v = np.array([r[q] for r in rows], dtype=float)
        bad = np.array([not r["passed"] for r in rows])
        edges = np.linspace(v.min(), v.max(), bins + 1)
        idx = np.clip(np.searchsorted(edges, v, side="right") - 1, 0, bins - 1)
        share = [float(bad[idx == b].mean()) if np.any(idx == b) else None
                 for b in range(bins)]  # None: no run in the bin
        out.append({"quantity": q, "sampled": [float(v.min()), float(v.max())],
                    "failed": [float(v[bad].min()), float(v[bad].max())],
                    "passed": ([float(v[~bad].min()), float(v[~bad].max())]
                               if np.any(~bad) else None),
                    "edges": [float(e) for e in edges], "failed_share": share,
                    "separation": _separation(v[bad], v[~bad])})
    return sorted(out, key=lambda x: -x["separation"])


def _separation(failed: np.ndarray, passed: np.ndarray) -> float:
    """|2 AUC - 1|, AUC the probability that a failed run's value exceeds a passed run's
    (ties count half): 0 when the quantity says nothing of failure, 1 when a threshold on
    it separates the failed runs from the passed ones. 0 when every run failed."""
    if failed.size == 0 or passed.size == 0:
        return 0.0
    from scipy.stats import mannwhitneyu
    u = float(mannwhitneyu(failed, passed).statistic)
    return abs(2.0 * u / (failed.size * passed.size) - 1.0)


def _metric_figure(c: dict[str, Any], rows: list[dict[str, Any]], model: Any,
                   path: Path) -> None:
    """Histograms of peak |S| / S_LIM and RMS e, and each against each sampled quantity."""
    import matplotlib.pyplot as plt

    from .atomic import savefig_atomic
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
            ax.set_xlabel(f"{_label(model, q)} (sampled)")
            ax.set_ylabel(label)
    if qs:
        axes[1][0].legend(fontsize=7)
    fig.suptitle(f"Campaign {c['name']}: {int(passed.sum())} of {len(rows)} runs passed")
    fig.tight_layout()
    savefig_atomic(fig, path, dpi=90)
    plt.close(fig)


def _failure_figure(c: dict[str, Any], rows: list[dict[str, Any]],
                    region: list[dict[str, Any]], model: Any, path: Path) -> None:
    """The failure region: the failed share across each deciding quantity's span, and the
    runs over the two quantities that decide most."""
    import matplotlib.pyplot as plt

    from .atomic import savefig_atomic
    top = region[:4]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for x in top:
        e = np.array(x["edges"])
        lo, hi = e[0], e[-1]
        centre = (0.5 * (e[:-1] + e[1:]) - lo) / (hi - lo) if hi > lo else np.zeros(len(e) - 1)
        share = np.array([np.nan if v is None else v for v in x["failed_share"]])
        axes[0].plot(centre, 100 * share, marker="o",
                     label=_label(model, x["quantity"]))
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
    axes[1].set_xlabel(_label(model, qx))
    axes[1].set_ylabel(_label(model, qy) if qy != "peak_S_over_S_LIM"
                       else "peak |S| / S_LIM after the transient [1]")
    axes[1].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    fig.suptitle(f"Campaign {c['name']}: where the {int((~passed).sum())} failed runs are")
    fig.tight_layout()
    savefig_atomic(fig, path, dpi=90)
    plt.close(fig)


def replay_commands(c: dict[str, Any], out: Path, run: int) -> list[str]:
    """The three commands that replay worst run `run`: the one-run SIL (which records the
    inputs the controller saw), ctl_replay on those inputs, and HIL over vcan."""
    sc = (out / "worst" / f"run-{run:06d}.toml").resolve()
    rdir = (out / "replay" / f"run-{run:06d}").resolve()
    case = c["case"]
    return [f"python -m host_sim run {sc} --case {case} --out {rdir}",
            f"build/host/ctl_replay {rdir}/{case}_params.json < {rdir}/{case}_inputs.csv",
            f"make hil SCENARIO={sc} CASE={case}"]


def _span(v: list[float] | None) -> str:
    return "-" if v is None else f"[{v[0]:.4g}, {v[1]:.4g}]"


def _not_plants_line(c: dict[str, Any], rows: list[dict[str, Any]]) -> str:
    bad = [r for r in rows if r["not_a_plant"] is not None]
    stress = c["sampling"]["stress"]
    return (f"- {len(bad)} draws were not plants the law can control (stress {stress:g} widens "
            f"the parameter ranges): not run, not in the rate; the first, run {bad[0]['run']}: "
            f"{bad[0]['not_a_plant']}")


def report(c: dict[str, Any], rows: list[dict[str, Any]], out: Path, wall: float,
           workers: int, interrupted: str | None,
           engine: dict[str, Any] | None = None) -> dict[str, Any]:
    """metrics, the success rate and its bound, the failure region, figures and the worst
    runs' scenarios. The rate counts the draws that are plants (see campaign.physical)."""
    import matplotlib
    matplotlib.use("Agg")
    plants = [r for r in rows if r["not_a_plant"] is None]
    n = len(plants)
    k = sum(1 for r in plants if r["passed"])
    lo, hi = clopper_pearson(k, n) if n else (0.0, 1.0)
    worst = sorted(plants, key=_badness)[: int(c["worst"])]
    wdir = output_dir(out / "worst")
    for r in worst:
        replay_scenario(c, r, wdir / f"run-{r['run']:06d}.toml")
    t_replay = time.perf_counter()
    replays = replay_worst(c, out, worst) if worst else []
    t_replay = time.perf_counter() - t_replay
    if replays:
        _worst_figure(c, replays, out / "worst.png")
    region = failure_region(plants)
    if plants:
        model = _setup(c)[2]
        _metric_figure(c, plants, model, out / "campaign.png")
        if region:
            _failure_figure(c, plants, region, model, out / "failure_region.png")
    summary = {"name": c["name"], "runs": n, "runs_planned": int(c["runs"]),
               "not_plants": len(rows) - n, "passed": k,
               "success_rate": k / n if n else None, "clopper_pearson_95": [lo, hi],
               "wall_s": wall, "workers": workers, "interrupted_by": interrupted,
               "worst": [r["run"] for r in worst], "failure_region": region}
    replayed = [{"run": r["run"], "campaign_peak": r["peak_S_over_S_LIM"], "replay_peak": pk,
                 "agrees": bool(math.isclose(pk, r["peak_S_over_S_LIM"], rel_tol=1e-9)
                                or (math.isnan(pk) and math.isnan(r["peak_S_over_S_LIM"])))}
                for r, _, pk in replays]
    summary["worst_replayed"] = replayed
    summary["replay_s"] = t_replay
    if engine is not None:
        summary.update(engine)
    stopped = f" (interrupted by {interrupted})" if interrupted else ""
    md = [f"# Campaign {c['name']}\n",
          f"- {n} of {c['runs']} runs{stopped}, {k} passed: success rate "
          f"{100 * k / max(n, 1):.2f}%, Clopper-Pearson 95% "
          f"[{100 * lo:.2f}%, {100 * hi:.2f}%]",
          f"- {wall:.1f} s wall on {workers} workers",
          f"- criteria: {c['criteria']}",
          f"- worst runs: {', '.join(str(r['run']) for r in worst)}"]
    if len(rows) > n:
        md.append(_not_plants_line(c, rows))
    if replayed:
        agree = sum(1 for x in replayed if x["agrees"])
        md.append(f"- the worst runs replayed with the one-run SIL in {t_replay:.1f} s: "
                  f"{agree} of {len(replayed)} give the campaign's peak |S| (to 1e-9)")
    if engine is not None:
        cost = engine["cost_s"]
        md.append("- where the time went (s, summed over workers): " + ", ".join(
            f"{k} {v:.1f}" for k, v in cost.items()))
        md.append(f"- peak resident memory {engine['peak_rss_bytes'] / 2**20:.0f} MiB "
                  f"({engine['peak_rss_measured']})")
    md += ["", "![campaign](campaign.png)", ""]
    if region:
        md += ["## Failure region", "",
               f"{n - k} runs failed. Per sampled quantity: the separation |2 AUC - 1| of "
               "failed from passed runs (0: unrelated, 1: a threshold separates them), and "
               "the share of failed runs across its span (5 equal bins, low to high); the "
               "quantity that decides most first:", "",
               "| quantity | separation | sampled | failed runs within | passed runs within "
               "| failed share per bin |", "|---|---|---|---|---|---|"]
        md += [f"| {x['quantity']} | {x['separation']:.2f} | {_span(x['sampled'])} | "
               f"{_span(x['failed'])} | {_span(x['passed'])} | "
               + " ".join("-" if v is None else f"{100 * v:.0f}%"
                          for v in x["failed_share"]) + " |" for x in region]
        md += ["", "![failure region](failure_region.png)", ""]
    if replays:
        md += ["## The worst runs", "", "![worst runs](worst.png)", "",
               "Each replays exactly (the one-run SIL, then the firmware core on the inputs "
               "it recorded, then HIL over vcan, lockstep identical to SIL):", ""]
        for r in worst:
            md += [f"Run {r['run']}:", "", "```sh", *replay_commands(c, out, r["run"]), "```",
                   ""]
    write_text_atomic(out / "report.md", "\n".join(md))
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary
