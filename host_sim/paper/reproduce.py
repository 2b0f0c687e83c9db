"""The paper's Section 4 reproduced: training, the cases of the paper scenario, figures, metrics.

Claims checked (docs/paper.md):
 1-2. adaptation improves the convergence of S over the fixed initial network,
 3.   with the switching term |S| is held at S_LIM under a disturbance that, without it,
      drives |S| well past S_LIM,
 4.   the estimate of g moves from its initial value (reported, not judged).

A run is written into OUT.partial, beside OUT, and its files are moved into OUT only when all
of them are written: OUT holds one complete run, the last one, whatever stopped a later one.
OUT.partial holds INCOMPLETE.md from the start of a run until it is moved; a run that a
signal, an error or a kill stopped leaves it there, saying what finished (docs/paper.md).
"""
from __future__ import annotations

import copy
import datetime
import json
import os
import shutil
import signal
import sys
from pathlib import Path
from typing import Any

from host_sim.design import training
from host_sim.design.training_figures import fig_training
from host_sim.report import plots
from host_sim.report.metrics import markdown_table, mode_line, run_metrics
from host_sim.sil import params as params_mod
from host_sim.sil import scenario
from host_sim.sil.native import SilController
from host_sim.sil.runner import RunResult, run_case
from host_sim.support.atomic import output_dir, write_text_atomic
from host_sim.support.interrupt import INTERRUPTIONS, signal_name, signals_deferred
from host_sim.support.paths import PAPER_SCENARIO, PAPER_TRAINING

DEFAULT_SCENARIO = PAPER_SCENARIO
DEFAULT_TRAINING = PAPER_TRAINING
TRACKING_CASES = ("fixed", "adapt", "adapt_sw")
PULSE_CASES = ("pulse_fixed", "pulse_fixed_sw", "pulse_step_adapt_sw")
MODES_CASE = "pulse_fixed_sw"  # run in both switching modes
MARK = "INCOMPLETE.md"  # in OUT.partial while a run is not complete


class PaperInterrupted(Exception):
    """A signal stopped one of the paper's runs; its partial result was saved at paths."""

    def __init__(self, result: RunResult, paths: list[Path]) -> None:
        super().__init__(f"case {result.case} interrupted by {result.interrupted}")
        self.result = result
        self.paths = paths


def check_claims(m: dict[str, dict[str, Any]], s_lim: float) -> dict[str, dict[str, Any]]:
    """The paper's claims as inequalities over the metrics of the named cases."""
    fixed, adapt, sw = m["fixed"], m["adapt"], m["adapt_sw"]
    pf, pfs = m["pulse_fixed"], m["pulse_fixed_sw"]
    g0 = adapt["theta_g_initial"][0]
    return {
        "1-2 adaptation improves S": {
            "holds": adapt["rms_S"] < 0.5 * fixed["rms_S"] and sw["rms_S"] < 0.5 * fixed["rms_S"],
            "detail": f"RMS S: fixed {fixed['rms_S']:.4f}, adapt {adapt['rms_S']:.4f}, "
                      f"adapt+switching {sw['rms_S']:.4f} (needs < half of fixed)"},
        "3 switching holds |S| at S_LIM": {
            "holds": (pf["pulse_median_abs_S"] > 2.5 * s_lim
                      and abs(pfs["pulse_median_abs_S"] - s_lim) < 0.2 * s_lim
                      and pfs["pulse_peak_abs_S"] < 2.0 * s_lim),
            "detail": f"over the pulse plateau, median |S| without switching "
                      f"{pf['pulse_median_abs_S']:.4f} (needs > 2.5 S_LIM), with switching "
                      f"{pfs['pulse_median_abs_S']:.4f} (needs within 20% of S_LIM) and peak "
                      f"{pfs['pulse_peak_abs_S']:.4f}, i.e. {pfs['above_s_lim_by']:.4f} above "
                      "S_LIM: the relay's one-sample step (needs < 2 S_LIM)"},
        "4 the g estimate moves": {
            "holds": abs(adapt["theta_g_final"][0] - g0) > 0.1 * abs(g0),
            "detail": f"theta_g: initial {g0:.3f}, final adapt {adapt['theta_g_final'][0]:.3f}, "
                      f"adapt+switching {sw['theta_g_final'][0]:.3f} (true g = k/m = 10)"},
    }


def partial_dir(out: Path) -> Path:
    """Where a run into out is written until it is complete: OUT.partial beside out."""
    base = Path(out) if Path(out).name else Path(out).resolve()
    return base.with_name(base.name + ".partial")


def _mark(work: Path, out: Path, text: str) -> None:
    """Write work's INCOMPLETE.md: what this run is, and text."""
    write_text_atomic(work / MARK, f"# An incomplete paper run\n\nThis folder holds a run of "
                      f"`python -m host_sim paper` that did not finish: {text}\n\n"
                      f"`{out}` holds the last complete run, untouched by this one. The next "
                      "run into it replaces this folder.\n")


def _fresh(work: Path) -> Path:
    """An empty OUT.partial: a previous incomplete run's is removed, anything else refused."""
    if os.path.lexists(work):
        if not work.is_dir() or work.is_symlink() or not (work / MARK).is_file():
            raise ValueError(f"{work}: exists and is not an incomplete paper run (no {MARK}); "
                             "move it away (a paper run writes there until it is complete)")
        shutil.rmtree(work)
    return output_dir(work)


def _publish(work: Path, out: Path, cases: list[str]) -> None:
    """Move every file of the complete run from work into out, signals held off meanwhile;
    an earlier interrupted run's <case>.partial.* files in out go, work goes."""
    with signals_deferred() as seen:
        for p in sorted(work.iterdir()):
            if p.name != MARK:
                os.replace(p, out / p.name)
        for c in cases:
            for stale in out.glob(f"{c}.partial.*"):
                stale.unlink()
        shutil.rmtree(work)
    if seen:  # held off while the run moved in (whole now), acted on now
        signal.raise_signal(seen[0])


def reproduce(out: Path, scenario_path: Path = DEFAULT_SCENARIO,
              training_path: Path = DEFAULT_TRAINING, progress: bool = True) -> dict[str, Any]:
    """Run everything and write figures, CSVs and metrics under out/ (by way of
    OUT.partial: see the module's docstring). Returns the metrics."""
    out = output_dir(out)
    work = _fresh(partial_dir(out))
    started = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
    _mark(work, out, f"it started at {started} and is still running, or was killed.")
    done: list[str] = []
    try:
        report = _run_into(work, out, scenario_path, training_path, progress, done)
    except BaseException as exc:
        finished = ", ".join(done) if done else "none"
        _mark(work, out, f"{_why(exc)}. Cases finished: {finished}.")
        raise
    _publish(work, out, done)
    return report


def _why(exc: BaseException) -> str:
    """What stopped a run, for INCOMPLETE.md."""
    if isinstance(exc, PaperInterrupted):
        return (f"{exc.result.interrupted} stopped case {exc.result.case} at step "
                f"{len(exc.result.t)} of {exc.result.steps_planned} (its partial result is "
                f"{exc.result.case}.partial.*)")
    if isinstance(exc, INTERRUPTIONS):
        return f"{signal_name(exc)} stopped it between cases"
    return f"it stopped on an error: {type(exc).__name__}: {exc}"


def _run_into(work: Path, out: Path, scenario_path: Path, training_path: Path,
              progress: bool, done: list[str]) -> dict[str, Any]:
    """The run, written into work; the report names its files as they will be, in out.
    Each case's name joins done once its files are written."""
    def say(msg: str) -> None:
        if progress:
            print(msg, file=sys.stderr, flush=True)

    say(f"training the f network from {training_path}")
    tr = training.train(training.load_training_file(training_path), training_path)
    params_path = out / "params.json"
    params_mod.save(tr.params, work / params_path.name)
    sc = scenario.load(scenario_path)
    shipped = sc.params()
    if shipped != tr.params:
        say(f"note: {sc.params_path} differs from a fresh training; this run uses the fresh "
            f"one ({params_path})")
    missing = [c for c in TRACKING_CASES + PULSE_CASES if c not in {x.name for x in sc.cases}]
    if missing:
        raise ValueError(f"{scenario_path}: the paper job needs the cases {missing}")
    figs = fig_training(tr, work)
    runs: dict[str, RunResult] = {}
    for name in TRACKING_CASES + PULSE_CASES:
        case = sc.case(name)
        say(f"case {name}: {case.title}")
        r = run_case(sc, case, SilController, params=tr.params, progress=progress)
        paths = r.save(work)
        if r.interrupted:
            raise PaperInterrupted(r, paths)
        done.append(name)
        runs[name] = r
    # the pulse with switching once more, in the discrete mode, beside the paper's relay
    base_case = sc.case(MODES_CASE)
    other = scenario.Case(name=f"{MODES_CASE}_discrete", title=f"{base_case.title} (discrete)",
                          overrides={**base_case.overrides, "switching_mode": "discrete"},
                          pulses=list(base_case.pulses))
    say(f"case {other.name}: {other.title}")
    r = run_case(sc, other, SilController, params=tr.params, progress=progress)
    paths = r.save(work)
    if r.interrupted:
        raise PaperInterrupted(r, paths)
    done.append(other.name)
    runs[other.name] = r
    # the adaptation through a saturation that the relay causes, under each anti-windup
    # policy: the switching pulse with a slow adaptation (gamma = 1), so that |S| does pass
    # S_LIM while the estimates adapt
    slow = copy.deepcopy(tr.params)
    slow["f"]["gamma"] = slow["g"]["gamma"] = 1.0
    policy_runs = []
    for policy in ("freeze", "uc", "none"):
        c = sc.case(MODES_CASE)
        case = scenario.Case(name=f"{MODES_CASE}_slow_adapt_{policy}",
                             title="Pulse, slow adaptation (gamma = 1), switching",
                             overrides={**c.overrides, "adapt": True,
                                        "actuator.antiwindup": policy},
                             pulses=list(c.pulses))
        say(f"case {case.name}: {case.title}, antiwindup {policy}")
        r = run_case(sc, case, SilController, params=slow, progress=progress)
        paths = r.save(work)
        if r.interrupted:
            raise PaperInterrupted(r, paths)
        done.append(case.name)
        policy_runs.append(r)
    figs.append(plots.fig_tracking([runs[n] for n in TRACKING_CASES], work))
    figs.append(plots.fig_control([runs[n] for n in TRACKING_CASES], work))
    pulse_starts = [p["start_s"] for n in PULSE_CASES for p in sc.case(n).pulses]
    pulse_ends = [p["end_s"] for n in PULSE_CASES for p in sc.case(n).pulses]
    window = (min(pulse_starts) - 0.3, max(pulse_ends) + 0.3)
    figs.append(plots.fig_pulse([runs[n] for n in PULSE_CASES], work, window))
    figs.append(plots.fig_modes(runs[MODES_CASE], runs[f"{MODES_CASE}_discrete"], work, window))
    figs.append(plots.fig_policies(policy_runs, work, window))
    s_lim = float(tr.params["s_lim"])
    metrics = {n: run_metrics(r, sc.transient_s) for n, r in runs.items()}
    table_cases = [n for n in runs if n != f"{MODES_CASE}_discrete"]
    claims = check_claims(metrics, s_lim)
    modes = {"paper": metrics[MODES_CASE], "discrete": metrics[f"{MODES_CASE}_discrete"]}
    lines = [mode_line(MODES_CASE, k, v, s_lim) for k, v in modes.items()]
    report = {"scenario": str(scenario_path), "params": str(params_path),
              "transient_s": sc.transient_s, "s_lim": s_lim,
              "training": {"fit_rms_error": tr.rms_error, "fit_max_error": tr.max_error},
              "cases": metrics, "claims": claims, "switching_modes": modes,
              "figures": [str(out / p.name) for p in figs]}
    write_text_atomic(work / "metrics.json", json.dumps(report, indent=1) + "\n")
    md = [f"# Paper reproduction ({sc.name})\n",
          markdown_table([metrics[n] for n in table_cases], s_lim),
          "\n## Claims\n"]
    md += [f"- **{k}**: {'holds' if v['holds'] else 'DOES NOT HOLD'}. {v['detail']}"
           for k, v in claims.items()]
    md += ["\n## The switching term at 1 kHz: the paper's relay and the discrete action\n",
           "Over the pulse plateau; peak and steps after the transient.\n", "```", *lines, "```",
           "", "| mode | peak abs S / S_LIM | steps above S_LIM | TV(u) per s "
           "| u_sw sign changes % | RMS S |", "|---|---|---|---|---|---|"]
    md += [f"| {k} | {v['peak_abs_S_after_transient'] / s_lim:.3f} | {v['steps_above_s_lim']} | "
           f"{v['tv_u_per_s']:.1f} | {v['u_sw_sign_changes_pct']:.1f} | {v['rms_S']:.4f} |"
           for k, v in modes.items()]
    md.append("\n## Figures\n")
    md += [f"![{p.stem}]({p.name})" for p in figs]
    write_text_atomic(work / "metrics.md", "\n".join(md) + "\n")
    say(f"wrote {out}/metrics.md, metrics.json, {len(figs)} figures and per-case CSVs")
    return report
