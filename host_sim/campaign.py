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

from .atomic import output_dir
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


def physical(model: Any, values: list[dict[str, float]]) -> list[str | None]:
    """For each draw of parameter values, None if the plant stays one the law can control, or
    why not: f or g not finite, or g zero or of the other sign than the nominal plant's, at a
    corner or centre of the operating region. A stress above 1 widens the ranges beyond what
    the plant file was checked for (a mass can reach zero), and such a draw is not a plant:
    it is counted and reported, not run."""
    import itertools

    from .batch import parameter_rows, vector_fg
    runs = len(values)
    if runs == 0:
        return []
    f, g = vector_fg(model, parameter_rows(model, values), runs)
    g_nom = float(model.g([0.5 * (s.region[0] + s.region[1]) for s in model.spec.states],
                          model.nominal()))
    axes = [(s.region[0], s.region[1], 0.5 * (s.region[0] + s.region[1]))
            for s in model.spec.states]
    why: list[str | None] = [None] * runs
    with np.errstate(all="ignore"):
        for corner in itertools.product(*axes):
            xs = [np.full(runs, v) for v in corner]
            try:
                fv, gv = f(xs), g(xs)
            except (ValueError, ZeroDivisionError, OverflowError, TypeError) as exc:
                raise ValueError(f"{model.path}: f or g cannot be evaluated at x = "
                                 f"{list(corner)} for sampled parameters: {exc}") from None
            bad_f = ~np.isfinite(fv)
            bad_g = ~np.isfinite(gv) | (gv == 0.0) | (np.sign(gv) != math.copysign(1.0, g_nom))
            for i in np.flatnonzero(bad_f | bad_g):
                if why[i] is None:
                    what = (f"f = {fv[i]:g}" if bad_f[i] else f"g = {gv[i]:g}")
                    why[i] = f"{what} at x = {[float(v) for v in corner]}"
    return why


def _peak_rss_bytes() -> int:
    import resource
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def run_chunk(c: dict[str, Any], start: int, stop: int) -> dict[str, Any]:
    """Runs start..stop-1 as one batch (metrics only, no trajectories kept). Runs in a
    worker; returns the rows (draw and metrics, one per run; a draw that is not a plant,
    see physical(), gets its reason and no metrics), where the worker's time went and its
    peak resident memory."""
    from .batch import run_batch
    t0 = time.perf_counter()
    sc, case, model, params = _setup(c)
    base_x0 = [float(v) for v in sc.plant.get("x0", [0.0] * model.order)]
    draws = [sample(c, model, base_x0, i) for i in range(start, stop)]
    seeds = [d["noise_seed"] if d["noise_seed"] is not None else
             int(sc.disturbance.get("seed", 0)) for d in draws]
    why = physical(model, [d["values"] for d in draws])
    live = [i for i, w in enumerate(why) if w is None]
    amp = np.asarray(sc.reference.get("amplitude", []), dtype=float)
    scaled = any(draws[i]["reference_scale"] != 1.0 for i in live) and amp.size > 0
    t1 = time.perf_counter()
    b = run_batch(sc, case, model, [draws[i]["values"] for i in live], params=params,
                  x0=np.array([draws[i]["x0"] for i in live]),
                  noise_seeds=[seeds[i] for i in live],
                  dist_scale=np.array([draws[i]["scale"] for i in live]),
                  amplitudes=np.array([amp * draws[i]["reference_scale"] for i in live])
                  if scaled else None, keep=False) if live else None
    t2 = time.perf_counter()
    s_lim = float(params["s_lim"])
    crit = c["criteria"]
    metrics: dict[int, dict[str, Any]] = {}
    if b is not None:
        m = b.metrics
        for j, i in enumerate(live):
            cnt = b.counters[j]
            peak = float(m.peak_s[j]) / s_lim if m.n_after else 0.0
            limited = float(m.limited[j]) / m.steps
            clamps = cnt["clamps_f"] + cnt["clamps_g"]
            numeric = cnt["numeric_faults"]
            ok = (peak <= crit["s_factor"] and math.isfinite(peak)
                  and (numeric == 0 or not crit["no_numeric_fault"])
                  and (clamps == 0 or not crit["no_clamp"])
                  and limited <= crit["max_limited_share"])
            metrics[i] = {
                "peak_S_over_S_LIM": peak,
                "rms_e": float(np.sqrt(m.sum_e2[j] / m.n_after)) if m.n_after else 0.0,
                "numeric_faults": numeric,
                "rejected": cnt["rejected_nonfinite"] + cnt["rejected_time"] + numeric,
                "clamps": clamps, "limited_share": limited, "passed": bool(ok)}
    rows = []
    for i, d in enumerate(draws):
        rows.append({"run": d["run"], **{f"p_{k}": v for k, v in d["values"].items()},
                     **{f"x0_{j + 1}": v for j, v in enumerate(d["x0"])},
                     "dist_scale": d["scale"], "noise_seed": seeds[i],
                     "reference_scale": d["reference_scale"], "not_a_plant": why[i],
                     **metrics.get(i, {**dict.fromkeys(COLUMNS), "passed": False})})
    t3 = time.perf_counter()
    seconds = {"setup": t1 - t0, **(b.seconds if b is not None else
                                    {"controller": 0.0, "plant": 0.0, "metrics": 0.0}),
               "rows": t3 - t2}
    seconds["metrics"] += seconds.pop("rows")
    return {"rows": rows, "seconds": seconds, "compute_s": t3 - t0,
            "peak_rss": _peak_rss_bytes()}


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

    from .campaign_report import report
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
        passed = plants = 0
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
                plants += sum(1 for r in part if r["not_a_plant"] is None)
                bar.update(len(part))
                bar.set_postfix(passed=f"{100 * passed / max(plants, 1):.1f}%",
                                **({"not_plants": len(rows) - plants}
                                   if plants < len(rows) else {}))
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

