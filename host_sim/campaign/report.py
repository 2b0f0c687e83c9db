"""A campaign's report: the success rate and its exact bound, figures, the failure region,
and the worst runs saved as scenarios that `host_sim run`, `ctl_replay` and `make hil` replay.
"""
from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from host_sim.campaign.analysis import clopper_pearson, failure_region
from host_sim.campaign.draws import setup
from host_sim.campaign.figures import failure_figure, metric_figure, worst_figure
from host_sim.support.atomic import output_dir, write_text_atomic
from host_sim.support.files import load_toml
from host_sim.support.interrupt import Flag


def replay_scenario(c: dict[str, Any], row: dict[str, Any], path: Path) -> None:
    """A scenario that `host_sim run` replays run row exactly (the scenario's, with the
    run's parameters, initial state, disturbance scale and noise seed)."""
    sc_src = load_toml(c["scenario"], "scenario file")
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
    from host_sim.sil import scenario
    from host_sim.sil.native import SilController
    from host_sim.sil.runner import run_case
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


def criteria_text(c: dict[str, Any], model: Any) -> str:
    """The campaign's pass criteria in words, with the plant file's target and its unit."""
    crit = c["criteria"]
    unit = model.spec.states[0].unit
    out = [f"peak |S| <= {crit['s_factor']:g} S_LIM after the transient"]
    if crit["tracking_target"]:
        out.append(f"RMS e <= {model.spec.target.rms_e_max:g}{' ' + unit if unit else ''} "
                   f"after the transient ({model.name}'s target)")
    if crit["no_numeric_fault"]:
        out.append("no numeric fault")
    if crit["no_clamp"]:
        out.append("no Omega_delta clamp")
    if crit["max_limited_share"] < 1.0:
        out.append(f"|u| at a limit in at most {100 * crit['max_limited_share']:g}% of the "
                   "periods")
    return "; ".join(out)


def acceptance(lo: float, require: float | None) -> tuple[bool, str]:
    """Whether the campaign is accepted, and the sentence that says so."""
    if require is None:
        return True, "no pass rate required"
    ok = lo >= require
    return ok, (f"{'accepted' if ok else 'NOT accepted'}: the 95% lower bound of the pass rate, "
                f"{100 * lo:.2f}%, is {'at least' if ok else 'below'} the "
                f"{100 * require:g}% required")


def failure_counts(plants: list[dict[str, Any]]) -> dict[str, int]:
    """How many runs failed each criterion (a run may fail several)."""
    counts: dict[str, int] = {}
    for r in plants:
        for why in (r.get("failed_by") or "").split(", "):
            if why:
                counts[why] = counts.get(why, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


def report(c: dict[str, Any], rows: list[dict[str, Any]], out: Path, wall: float,
           workers: int, interrupted: str | Flag | None, require: float | None = None,
           engine: dict[str, Any] | None = None) -> dict[str, Any]:
    """metrics, the success rate and its bound, whether that meets require (a fraction; see
    acceptance), the failure region, figures and the worst runs' scenarios. The rate counts
    the draws that are plants (see host_sim.campaign.draws.physical).
    interrupted: the signal that stopped the campaign, or a Flag still watched: an
    interrupted campaign's worst runs are saved but not replayed, a signal while the report
    is written skips the figures not drawn yet, and the report links only figures drawn."""
    import matplotlib
    matplotlib.use("Agg")

    def signal_name() -> str | None:
        return interrupted.name if isinstance(interrupted, Flag) else interrupted
    before = signal_name()

    def late() -> bool:  # a signal since the report began: what is left is skipped
        return before is None and signal_name() is not None
    plants = [r for r in rows if r["not_a_plant"] is None]
    n = len(plants)
    k = sum(1 for r in plants if r["passed"])
    lo, hi = clopper_pearson(k, n) if n else (0.0, 1.0)
    worst = sorted(plants, key=_badness)[: int(c["worst"])]
    wdir = output_dir(out / "worst")
    for r in worst:
        replay_scenario(c, r, wdir / f"run-{r['run']:06d}.toml")
    t_replay = time.perf_counter()
    replays = replay_worst(c, out, worst) if worst and signal_name() is None else []
    t_replay = time.perf_counter() - t_replay
    if replays and not late():
        worst_figure(c, replays, out / "worst.png")
    region = failure_region(plants)
    model = setup(c)[2]
    accepted, verdict = acceptance(lo, require)
    failed_by = failure_counts(plants)
    if plants and not late():
        metric_figure(c, plants, model, out / "campaign.png")
        if region and not late():
            failure_figure(c, plants, region, model, out / "failure_region.png")
    stopped_by = signal_name()
    summary = {"name": c["name"], "runs": n, "runs_planned": int(c["runs"]),
               "not_plants": len(rows) - n, "passed": k,
               "success_rate": k / n if n else None, "clopper_pearson_95": [lo, hi],
               "wall_s": wall, "workers": workers, "interrupted_by": stopped_by,
               "required_lower_bound": require, "accepted": accepted, "failed_by": failed_by,
               "worst": [r["run"] for r in worst], "failure_region": region}
    replayed = [{"run": r["run"], "campaign_peak": r["peak_S_over_S_LIM"], "replay_peak": pk,
                 "agrees": bool(math.isclose(pk, r["peak_S_over_S_LIM"], rel_tol=1e-9)
                                or (math.isnan(pk) and math.isnan(r["peak_S_over_S_LIM"])))}
                for r, _, pk in replays]
    summary["worst_replayed"] = replayed
    summary["replay_s"] = t_replay
    if engine is not None:
        summary.update(engine)
    stopped = f" (interrupted by {stopped_by})" if stopped_by else ""
    md = [f"# Campaign {c['name']}\n"]
    if stopped_by:
        md += [f"**Interrupted by {stopped_by}: {len(rows)} of {c['runs']} planned runs "
               "finished**" + (" (the worst runs are saved, not replayed)" if worst else "")
               + "\n"]
    md += [
          f"- {n} of {c['runs']} runs{stopped}, {k} passed: success rate "
          f"{100 * k / max(n, 1):.2f}%, Clopper-Pearson 95% "
          f"[{100 * lo:.2f}%, {100 * hi:.2f}%]",
          f"- {verdict}",
          f"- {wall:.1f} s wall on {workers} workers",
          f"- a run passes with {criteria_text(c, model)}",
          f"- worst runs: {', '.join(str(r['run']) for r in worst)}"]
    if failed_by:
        md.append("- the failed runs, by the criterion they failed (a run may fail several): "
                  + ", ".join(f"{k} {v}" for k, v in failed_by.items()))
    if len(rows) > n:
        md.append(_not_plants_line(c, rows))
    if replayed:
        agree = sum(1 for x in replayed if x["agrees"])
        md.append(f"- the worst runs replayed with the one-run SIL in {t_replay:.1f} s: "
                  f"{agree} of {len(replayed)} give the campaign's peak |S| (to 1e-9)")
    if engine is not None:
        cost = engine["cost_s"]
        md.append(f"- the closed loops ran in {engine.get('loop', 'numpy')}; where the time "
                  "went (s, summed over workers): " + ", ".join(
                      f"{k} {v:.1f}" for k, v in cost.items()))
        md.append(f"- peak resident memory {engine['peak_rss_bytes'] / 2**20:.0f} MiB "
                  f"({engine['peak_rss_measured']})")
    if (out / "campaign.png").exists():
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
        if (out / "failure_region.png").exists():
            md += ["", "![failure region](failure_region.png)", ""]
    if replays:
        md += ["## The worst runs", "", *(["![worst runs](worst.png)", ""]
                                          if (out / "worst.png").exists() else []),
               "Each replays exactly (the one-run SIL, then the firmware core on the inputs "
               "it recorded, then HIL over vcan, lockstep identical to SIL):", ""]
        for r in worst:
            md += [f"Run {r['run']}:", "", "```sh", *replay_commands(c, out, r["run"]), "```",
                   ""]
    write_text_atomic(out / "report.md", "\n".join(md))
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary
