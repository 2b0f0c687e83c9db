"""Robustness campaigns: many closed-loop runs over the uncertainty, on Dask distributed.

`python -m host_sim campaign FILE [--runs N] [--workers W | --scheduler ADDRESS] [-o DIR]`

Each run draws its plant parameters (uniform in the plant file's ranges, widened by the
stress factor), its initial state, its disturbance scale and its noise stream from
numpy's SeedSequence([seed, run index]), so a run's result depends on the master seed and
its index only, never on the workers or the chunking. Chunks of runs go to Dask workers;
each loads the SIL library itself (ctypes handles do not pickle) and runs its chunk as one
batch (host_sim.batch), returning one row of metrics per run. Rows are written as chunks
finish (Parquet parts), so Ctrl-C keeps what is done. The report gives the success rate with
a Clopper-Pearson 95% bound, histograms, each metric against each sampled parameter, and the
worst runs, each saved as a scenario that `python -m host_sim run` replays exactly.
"""
from __future__ import annotations

import copy
import json
import math
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import output_dir, write_text_atomic
from .schemas import common as schema
from .schemas.campaign import CampaignFile

COLUMNS = ("peak_S_over_S_LIM", "rms_e", "numeric_faults", "rejected", "clamps",
           "limited_share", "passed")


def load(path: str | Path) -> dict[str, Any]:
    """A campaign file, checked, with its paths made absolute (a plain, picklable dict)."""
    from .params import read_bytes
    path = Path(path)
    try:
        data = tomllib.loads(read_bytes(path, "campaign file").decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    c = schema.validate(CampaignFile, data, path).model_dump()
    c["scenario"] = str((path.parent / c["scenario"]).resolve())
    if c["params"] is not None:
        c["params"] = str((path.parent / c["params"]).resolve())
    c["path"] = str(path)
    return c


_SETUP_CACHE: dict[str, tuple[Any, Any, Any, dict[str, Any]]] = {}


def _setup(c: dict[str, Any]) -> tuple[Any, Any, Any, dict[str, Any]]:
    """The scenario, its case, the plant file and the controller of a campaign (loaded once
    per process: a worker runs many chunks of one campaign, and sympy is slow to parse)."""
    key = json.dumps(c, sort_keys=True)
    if key not in _SETUP_CACHE:
        _SETUP_CACHE.clear()
        _SETUP_CACHE[key] = _load_setup(c)
    sc, case, model, params = _SETUP_CACHE[key]
    return copy.deepcopy(sc), copy.deepcopy(case), model, copy.deepcopy(params)


def _load_setup(c: dict[str, Any]) -> tuple[Any, Any, Any, dict[str, Any]]:
    from . import params as params_mod
    from . import plantfile, scenario
    sc = scenario.load(c["scenario"])
    if sc.plant.get("model") != "file":
        raise ValueError(f"{c['path']}: the scenario's plant must be a plant file (model = "
                         "\"file\"): campaigns sample its parameter ranges")
    if c["duration_s"] is not None:
        sc.duration_s = float(c["duration_s"])
    if c["transient_s"] is not None:
        sc.transient_s = float(c["transient_s"])
    model = plantfile.find(str(sc.plant["file"]))
    noise = c["sampling"]["measurement_noise"]
    if noise is not None:
        if len(noise) != model.order:
            raise ValueError(f"{c['path']}: sampling.measurement_noise needs {model.order} "
                             f"values (one per state of {model.name}), got {len(noise)}")
        sc.disturbance = {**sc.disturbance, "measurement_noise": [float(w) for w in noise]}
    params = params_mod.load(c["params"]) if c["params"] else sc.params()
    return sc, sc.case(c["case"]), model, params


def sample(c: dict[str, Any], model: Any, base_x0: list[float], index: int) -> dict[str, Any]:
    """Run index's draw: parameter values, initial state, disturbance scale, noise seed and
    reference scale (drawn in that order, so a new draw never changes the earlier ones)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(c["seed"]), int(index)]))
    s = c["sampling"]
    values = {}
    for k, p in model.spec.parameters.items():
        lo, hi = p.range
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * float(s["stress"])
        values[k] = float(rng.uniform(mid - half, mid + half)) if half > 0 else float(lo)
    spread = list(s["x0_spread"]) + [0.0] * (len(base_x0) - len(s["x0_spread"]))
    x0 = [float(v + rng.uniform(-w, w)) if w > 0 else float(v)
          for v, w in zip(base_x0, spread)]
    lo, hi = s["disturbance_scale"]
    scale = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    seed = int(rng.integers(0, 2**31 - 1)) if s["noise_seeds"] else None
    lo, hi = s["reference_scale"]
    ref_scale = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    return {"run": index, "values": values, "x0": x0, "scale": scale, "noise_seed": seed,
            "reference_scale": ref_scale}


def _peak_rss_bytes() -> int:
    import resource
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def run_chunk(c: dict[str, Any], start: int, stop: int) -> dict[str, Any]:
    """Runs start..stop-1 as one batch (metrics only, no trajectories kept). Runs in a
    worker; returns the rows (draw and metrics, one per run), where the worker's time went
    and its peak resident memory."""
    from .batch import run_batch
    t0 = time.perf_counter()
    sc, case, model, params = _setup(c)
    base_x0 = [float(v) for v in sc.plant.get("x0", [0.0] * model.order)]
    draws = [sample(c, model, base_x0, i) for i in range(start, stop)]
    seeds = [d["noise_seed"] if d["noise_seed"] is not None else
             int(sc.disturbance.get("seed", 0)) for d in draws]
    amp = np.asarray(sc.reference.get("amplitude", []), dtype=float)
    scaled = any(d["reference_scale"] != 1.0 for d in draws) and amp.size > 0
    t1 = time.perf_counter()
    b = run_batch(sc, case, model, [d["values"] for d in draws], params=params,
                  x0=np.array([d["x0"] for d in draws]), noise_seeds=seeds,
                  dist_scale=np.array([d["scale"] for d in draws]),
                  amplitudes=np.array([amp * d["reference_scale"] for d in draws])
                  if scaled else None, keep=False)
    t2 = time.perf_counter()
    s_lim = float(params["s_lim"])
    crit = c["criteria"]
    m = b.metrics
    rows = []
    for i, d in enumerate(draws):
        cnt = b.counters[i]
        peak = float(m.peak_s[i]) / s_lim if m.n_after else 0.0
        limited = float(m.limited[i]) / m.steps
        clamps = cnt["clamps_f"] + cnt["clamps_g"]
        numeric = cnt["numeric_faults"]
        ok = (peak <= crit["s_factor"] and math.isfinite(peak)
              and (numeric == 0 or not crit["no_numeric_fault"])
              and (clamps == 0 or not crit["no_clamp"])
              and limited <= crit["max_limited_share"])
        rows.append({"run": d["run"], **{f"p_{k}": v for k, v in d["values"].items()},
                     **{f"x0_{j + 1}": v for j, v in enumerate(d["x0"])},
                     "dist_scale": d["scale"], "noise_seed": seeds[i],
                     "reference_scale": d["reference_scale"],
                     "peak_S_over_S_LIM": peak,
                     "rms_e": float(np.sqrt(m.sum_e2[i] / m.n_after)) if m.n_after else 0.0,
                     "numeric_faults": numeric,
                     "rejected": cnt["rejected_nonfinite"] + cnt["rejected_time"] + numeric,
                     "clamps": clamps, "limited_share": limited, "passed": bool(ok)})
    t3 = time.perf_counter()
    seconds = {"setup": t1 - t0, **b.seconds, "rows": t3 - t2}
    seconds["metrics"] += seconds.pop("rows")
    return {"rows": rows, "seconds": seconds, "compute_s": t3 - t0,
            "peak_rss": _peak_rss_bytes()}


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) two-sided interval of a success rate k / n."""
    from scipy.stats import beta
    a = 1.0 - level
    lo = float(beta.ppf(a / 2, k, n - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(1 - a / 2, k + 1, n - k)) if k < n else 1.0
    return lo, hi


def chunks(runs: int, workers: int, size: int | None = None) -> list[tuple[int, int]]:
    """Chunks of runs. A batch pays a few hundred numpy calls per period whatever its size,
    so chunks are large (at most CHUNK runs: a chunk's memory does not grow with the runs'
    length, but Ctrl-C loses the chunks in flight), and at least two per worker once the
    runs allow, so that no worker waits for another's last chunk for long."""
    size = size or max(1, min(CHUNK, math.ceil(runs / (2 * max(workers, 1)))))
    return [(a, min(a + size, runs)) for a in range(0, runs, size)]


CHUNK = 1000


class _MemorySampler:
    """The resident memory of this process and all its descendants (the embedded cluster's
    nannies and workers), summed, sampled every 0.25 s in a thread; peak in bytes."""

    def __init__(self) -> None:
        import threading

        import psutil
        self._psutil = psutil
        self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def sample(self) -> int:
        me = self._psutil.Process()
        total = 0
        for proc in [me, *me.children(recursive=True)]:
            try:
                total += proc.memory_info().rss
            except (self._psutil.NoSuchProcess, self._psutil.AccessDenied):
                pass
        self.peak = max(self.peak, total)
        return total

    def _run(self) -> None:
        while not self._stop.wait(0.25):
            self.sample()

    def stop(self) -> int:
        self._stop.set()
        self._thread.join(timeout=5)
        return self.peak


def _quiet_worker() -> None:
    """In an embedded worker: Dask's own log at critical only. A chunk that fails reaches
    the client as its future's exception; what the log would add is the noise of a
    shutdown (a heartbeat that finds the scheduler gone after Ctrl-C)."""
    import logging
    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def _local_cluster(local_cluster: Any, workers: int) -> Any:
    """The embedded cluster: one single-threaded worker process per worker, on 127.0.0.1.
    The workers are started with SIGINT ignored (they inherit it), so that Ctrl-C, which the
    terminal sends to every process of the group, is the client's alone to handle: it keeps
    what is done and closes the cluster, and the workers print no KeyboardInterrupt."""
    import signal
    import threading
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        return local_cluster(n_workers=workers, threads_per_worker=1, processes=True,
                             host="127.0.0.1", dashboard_address=None)
    finally:
        if main:
            signal.signal(signal.SIGINT, old)


def run(c: dict[str, Any], out: Path, workers: int = 2, scheduler: str | None = None,
        progress: bool = True, chunk: int | None = None) -> dict[str, Any]:
    """Run a campaign on Dask (an embedded LocalCluster, or the scheduler at ADDRESS)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from .interrupt import INTERRUPTIONS, signal_name
    out = output_dir(out)
    parts = output_dir(out / "parts")
    for old in parts.glob("*.parquet"):
        old.unlink()
    runs = int(c["runs"])
    memory = _MemorySampler()
    cluster = None
    if scheduler is None:
        cluster = _local_cluster(LocalCluster, workers)
        client = Client(cluster)
        client.run(_quiet_worker)  # a chunk cancelled by Ctrl-C is not worth a warning
    else:
        client = Client(scheduler)
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    cost = {"setup": 0.0, "controller": 0.0, "plant": 0.0, "metrics": 0.0}
    compute = 0.0
    worker_rss: list[int] = []
    interrupted = None
    n_workers = len(client.scheduler_info()["workers"])
    try:
        futures = [client.submit(run_chunk, c, a, b, pure=False)
                   for a, b in chunks(runs, n_workers, chunk)]
        bar = tqdm(total=runs, unit="run", disable=not progress, file=sys.stderr)
        passed = 0
        try:
            for i, fut in enumerate(as_completed(futures)):
                res = fut.result()
                part = res["rows"]
                pq.write_table(pa.Table.from_pylist(part), parts / f"part-{i:05d}.parquet")
                rows.extend(part)
                for k, v in res["seconds"].items():
                    cost[k] = cost.get(k, 0.0) + v
                compute += res["compute_s"]
                worker_rss.append(res["peak_rss"])
                passed += sum(1 for r in part if r["passed"])
                bar.update(len(part))
                bar.set_postfix(passed=f"{100 * passed / len(rows):.1f}%")
        except INTERRUPTIONS as exc:
            interrupted = signal_name(exc)
            if cluster is not None:  # the shutdown that follows is ours, not news
                import logging
                logging.getLogger("distributed").setLevel(logging.CRITICAL)
        finally:
            bar.close()
        wall = time.perf_counter() - start
    finally:
        if interrupted:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()
        peak = memory.stop()
    cost["transfer, scheduling and idle"] = max(0.0, n_workers * wall - compute)
    rows.sort(key=lambda r: r["run"])
    if rows:
        pq.write_table(pa.Table.from_pylist(rows), out / "runs.parquet")
    summary = report(c, rows, out, wall, n_workers, interrupted,
                     {"cost_s": cost, "peak_rss_bytes": peak,
                      "peak_rss_measured": "this process and its children" +
                      ("" if scheduler is None else " (not the external cluster's)"),
                      "worker_peak_rss_bytes": max(worker_rss, default=0)})
    return summary


def _replay_scenario(c: dict[str, Any], row: dict[str, Any], path: Path) -> None:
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


def report(c: dict[str, Any], rows: list[dict[str, Any]], out: Path, wall: float,
           workers: int, interrupted: str | None,
           engine: dict[str, Any] | None = None) -> dict[str, Any]:
    """metrics, the success rate and its bound, figures and the worst runs' scenarios."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .atomic import savefig_atomic
    n = len(rows)
    k = sum(1 for r in rows if r["passed"])
    lo, hi = clopper_pearson(k, n) if n else (0.0, 1.0)
    worst = sorted(rows, key=_badness)[: int(c["worst"])]
    wdir = output_dir(out / "worst")
    for r in worst:
        _replay_scenario(c, r, wdir / f"run-{r['run']:06d}.toml")
    t_replay = time.perf_counter()
    replays = replay_worst(c, out, worst) if worst else []
    t_replay = time.perf_counter() - t_replay
    if replays:
        _worst_figure(c, replays, out / "worst.png")
    params = sorted(key for key in {k for r in rows for k in r if k.startswith("p_")}
                    if len({r[key] for r in rows}) > 1)  # the sampled ones, not the fixed
    params += [k for k in ("dist_scale", "reference_scale")
               if rows and len({r[k] for r in rows}) > 1]
    if rows:
        model = _setup(c)[2]
        y_unit = model.spec.states[0].unit or "units of y"
        fig, axes = plt.subplots(1 + len(params), 2, figsize=(10, 3 + 2.2 * len(params)),
                                 squeeze=False)
        peak = np.array([r["peak_S_over_S_LIM"] for r in rows])
        rms = np.array([r["rms_e"] for r in rows])
        passed = np.array([r["passed"] for r in rows])
        axes[0][0].hist(peak, bins=30)
        axes[0][0].axvline(c["criteria"]["s_factor"], color="r", ls="--", label="criterion")
        axes[0][0].set_xlabel("peak |S| / S_LIM after the transient [1]")
        axes[0][0].set_ylabel("runs")
        axes[0][0].legend(fontsize=8)
        axes[0][1].hist(rms, bins=30)
        axes[0][1].set_xlabel(f"RMS e after the transient [{y_unit}]")
        axes[0][1].set_ylabel("runs")
        for j, p in enumerate(params, start=1):
            v = np.array([r[p] for r in rows])
            for col, (metric, label) in enumerate(((peak, "peak |S| / S_LIM [1]"),
                                                   (rms, f"RMS e [{y_unit}]"))):
                ax = axes[j][col]
                ax.scatter(v[passed], metric[passed], s=4, label="passed")
                if np.any(~passed):
                    ax.scatter(v[~passed], metric[~passed], s=6, color="r", label="failed")
                name = p[2:] if p.startswith("p_") else p
                unit = model.spec.parameters[name].unit if p.startswith("p_") else ""
                ax.set_xlabel(f"{name} (sampled) [{unit or '1'}]")
                ax.set_ylabel(label)
        axes[1 if params else 0][0].legend(fontsize=7) if params else None
        fig.suptitle(f"Campaign {c['name']}: {k} of {n} runs passed")
        fig.tight_layout()
        savefig_atomic(fig, out / "campaign.png", dpi=90)
        plt.close(fig)
    summary = {"name": c["name"], "runs": n, "runs_planned": int(c["runs"]), "passed": k,
               "success_rate": k / n if n else None, "clopper_pearson_95": [lo, hi],
               "wall_s": wall, "workers": workers, "interrupted_by": interrupted,
               "worst": [r["run"] for r in worst]}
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
          f"- worst runs (replay with `python -m host_sim run worst/run-N.toml`): "
          f"{', '.join(str(r['run']) for r in worst)}"]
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
    if replays:
        md += ["![worst runs](worst.png)", ""]
    write_text_atomic(out / "report.md", "\n".join(md))
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary
