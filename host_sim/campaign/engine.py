"""The campaign engine: chunks of runs as batches on Dask distributed workers.

`python -m host_sim campaign FILE [--runs N] [--workers W | --scheduler ADDRESS] [-o DIR]`

Chunks of runs go to Dask workers; each loads the SIL library itself (ctypes handles do not
pickle) and runs its chunk as one batch (host_sim.sil.batch), returning one row of metrics
per run. Rows are written as chunks finish (Parquet parts), so Ctrl-C keeps what is done.
host_sim.campaign.report then gives the success rate with a Clopper-Pearson 95% bound,
histograms, each metric against each sampled parameter, and the worst runs, each saved as a
scenario that `python -m host_sim run` replays exactly.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from host_sim.campaign.draws import physical, sample, setup
from host_sim.support.atomic import output_dir
from host_sim.support.interrupt import Flag, signals_flagged

COLUMNS = ("peak_S_over_S_LIM", "rms_e", "target_met", "numeric_faults", "rejected", "clamps",
           "limited_share", "passed", "failed_by")  # a run's metrics and verdict


def judge(crit: dict[str, Any], rms_e_max: float, peak: float, rms_e: float, numeric: int,
          clamps: int, limited: float) -> tuple[bool, str | None]:
    """A run's verdict under the campaign's [criteria]: passed, and if not, the criteria it
    failed, comma-separated ("peak |S|", "target", "numeric fault", "clamp", "saturation").
    rms_e_max is the plant file's tracking target (RMS e after the transient)."""
    failed = []
    if not (math.isfinite(peak) and peak <= crit["s_factor"]):
        failed.append("peak |S|")
    if crit["tracking_target"] and not (math.isfinite(rms_e) and rms_e <= rms_e_max):
        failed.append("target")
    if crit["no_numeric_fault"] and numeric != 0:
        failed.append("numeric fault")
    if crit["no_clamp"] and clamps != 0:
        failed.append("clamp")
    if not limited <= crit["max_limited_share"]:
        failed.append("saturation")
    return not failed, ", ".join(failed) or None


def _peak_rss_bytes() -> int:
    import resource
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def run_chunk(c: dict[str, Any], start: int, stop: int) -> dict[str, Any]:
    """Runs start..stop-1 as one batch (metrics only, no trajectories kept). Runs in a
    worker; returns the rows (draw and metrics, one per run; a draw that is not a plant,
    see physical(), gets its reason and no metrics), where the worker's time went and its
    peak resident memory."""
    from host_sim.sil.batch import run_batch
    t0 = time.perf_counter()
    sc, case, model, params = setup(c)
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
    rms_e_max = float(model.spec.target.rms_e_max)
    metrics: dict[int, dict[str, Any]] = {}
    if b is not None:
        m = b.metrics
        for j, i in enumerate(live):
            cnt = b.counters[j]
            peak = float(m.peak_s[j]) / s_lim if m.n_after else 0.0
            limited = float(m.limited[j]) / m.steps
            clamps = cnt["clamps_f"] + cnt["clamps_g"]
            numeric = cnt["numeric_faults"]
            rms_e = float(np.sqrt(m.sum_e2[j] / m.n_after)) if m.n_after else 0.0
            ok, failed_by = judge(crit, rms_e_max, peak, rms_e, numeric, clamps, limited)
            metrics[i] = {
                "peak_S_over_S_LIM": peak, "rms_e": rms_e,
                "target_met": bool(math.isfinite(rms_e) and rms_e <= rms_e_max),
                "numeric_faults": numeric,
                "rejected": cnt["rejected_nonfinite"] + cnt["rejected_time"] + numeric,
                "clamps": clamps, "limited_share": limited, "passed": ok,
                "failed_by": failed_by}
    rows = []
    for i, d in enumerate(draws):
        rows.append({"run": d["run"], **{f"p_{k}": v for k, v in d["values"].items()},
                     **{f"x0_{j + 1}": v for j, v in enumerate(d["x0"])},
                     "dist_scale": d["scale"], "noise_seed": seeds[i],
                     "reference_scale": d["reference_scale"], "not_a_plant": why[i],
                     **metrics.get(i, {**dict.fromkeys(COLUMNS), "passed": False,
                                       "failed_by": "not a plant"})})
    t3 = time.perf_counter()
    seconds = {"setup": t1 - t0, **(b.seconds if b is not None else {}),
               "metrics": (b.seconds.get("metrics", 0.0) if b is not None else 0.0) + t3 - t2}
    return {"rows": rows, "seconds": seconds, "compute_s": t3 - t0,
            "peak_rss": _peak_rss_bytes(), "engine": b.engine if b is not None else None}


def chunks(runs: int, workers: int, size: int | None = None) -> list[tuple[int, int]]:
    """Chunks of runs. A batch pays a few hundred numpy calls per period whatever its size,
    so chunks are large (at most CHUNK runs: a chunk's memory does not grow with the runs'
    length, but Ctrl-C loses the chunks in flight), and at least two per worker once the
    runs allow, so that no worker waits for another's last chunk for long."""
    size = size or max(1, min(CHUNK, math.ceil(runs / (2 * max(workers, 1)))))
    return [(a, min(a + size, runs)) for a in range(0, runs, size)]


CHUNK = 1000
FIGURES = ("campaign.png", "failure_region.png", "worst.png")  # what the report may link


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


_WATCH = ("import os, signal, sys\n"
          "signal.signal(signal.SIGINT, lambda *_: os._exit(7))\n"
          "print('ready', flush=True)\n"
          "sys.stdin.read()\n")  # exits 7 on SIGINT, 0 when its stdin closes


def _local_cluster(local_cluster: Any, workers: int, flag: Flag) -> Any:
    """The embedded cluster: one single-threaded worker process per worker, on 127.0.0.1.
    The workers are started with SIGINT ignored (they inherit it), so that Ctrl-C, which the
    terminal sends to every process of the group, is the client's alone to handle: it keeps
    what is done and closes the cluster, and the workers print no KeyboardInterrupt. (A
    blocked signal would not do: a spawned process starts with an empty mask.) While they
    start this process ignores SIGINT too; a Ctrl-C then reaches a small watcher process of
    the same group instead, and the flag is set once the cluster is up."""
    import signal
    import subprocess
    import threading
    kw = {"n_workers": workers, "threads_per_worker": 1, "processes": True,
          "host": "127.0.0.1", "dashboard_address": None}
    if threading.current_thread() is not threading.main_thread():
        return local_cluster(**kw)
    # the watcher starts with SIGINT ignored (so that none can kill it before its handler is
    # set: until then this process still notes SIGINT itself), then sets its own handler
    watcher = subprocess.Popen(["/bin/sh", "-c", 'trap "" INT; exec "$0" -I -c "$1"',
                                sys.executable, _WATCH], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE)
    assert watcher.stdin is not None and watcher.stdout is not None
    watcher.stdout.readline()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return local_cluster(**kw)
    finally:
        signal.signal(signal.SIGINT, old)
        watcher.stdin.close()
        if watcher.wait() == 7:
            flag.note(signal.SIGINT)
        watcher.stdout.close()


def _say(progress: bool, text: str) -> None:
    if progress:
        print(text, file=sys.stderr, flush=True)


def run(c: dict[str, Any], out: Path, workers: int = 2, scheduler: str | None = None,
        progress: bool = True, chunk: int | None = None,
        require: float | None = None, flag: Flag | None = None) -> dict[str, Any]:
    """Run a campaign on Dask (an embedded LocalCluster, or the scheduler at ADDRESS).
    require: the campaign is accepted (summary["accepted"]) when the lower end of the pass
    rate's Clopper-Pearson 95% interval is at least this fraction (None: no requirement).
    SIGINT, SIGTERM or SIGHUP at any moment (flag: one the caller already watches) stops it:
    the chunks finished are kept, the cluster is closed, and the report, written with what
    there is, says so (summary["interrupted_by"])."""
    with signals_flagged(flag) as flag:
        return _run(c, out, workers, scheduler, progress, chunk, require, flag)


def _run(c: dict[str, Any], out: Path, workers: int, scheduler: str | None, progress: bool,
         chunk: int | None, require: float | None, flag: Flag) -> dict[str, Any]:
    import pyarrow as pa
    import pyarrow.parquet as pq
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from host_sim.campaign.report import report
    out = output_dir(out)
    parts = output_dir(out / "parts")
    for old in [*parts.glob("*.parquet"), *(out / "worst").glob("run-*.toml"),
                *(out / f for f in FIGURES)]:
        old.unlink(missing_ok=True)  # a figure left by an earlier run would be linked
    runs = int(c["runs"])
    name = c["name"]
    memory = _MemorySampler()
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    cost: dict[str, float] = {"setup": 0.0}
    engines: set[str] = set()
    compute = 0.0
    worker_rss: list[int] = []
    n_workers = 0 if scheduler is None else 1
    cluster = client = None
    futures: list[Any] = []
    try:
        if not flag:
            _say(progress, f"campaign {name}: " + (f"starting {workers} workers" if scheduler
                 is None else f"connecting to {scheduler}") + f" for {runs} runs")
            if scheduler is None:
                cluster = _local_cluster(LocalCluster, workers, flag)
                client = Client(cluster)
                client.run(_quiet_worker)  # a chunk cancelled by Ctrl-C is not worth a warning
            else:
                client = Client(scheduler)
            n_workers = len(client.scheduler_info()["workers"])
        if not flag:
            assert client is not None
            plan = chunks(runs, n_workers, chunk)
            _say(progress, f"campaign {name}: {runs} runs in {len(plan)} chunks on "
                           f"{n_workers} workers")
            futures = [client.submit(run_chunk, c, a, b, pure=False) for a, b in plan]
            bar = tqdm(total=runs, unit="run", disable=not progress, file=sys.stderr)
            passed = plants = i = 0
            done = as_completed(futures)
            try:
                while not flag and not done.is_empty():
                    ready = done.next_batch(block=False)
                    if not ready:
                        time.sleep(0.05)  # a signal only sets the flag: look at it often
                    for fut in ready:
                        res = fut.result()
                        part = res["rows"]
                        pq.write_table(pa.Table.from_pylist(part),
                                       parts / f"part-{i:05d}.parquet")
                        i += 1
                        rows.extend(part)
                        for k, v in res["seconds"].items():
                            cost[k] = cost.get(k, 0.0) + v
                        compute += res["compute_s"]
                        if res["engine"] is not None:
                            engines.add(res["engine"].replace(" (cached)", ""))
                        worker_rss.append(res["peak_rss"])
                        passed += sum(1 for r in part if r["passed"])
                        plants += sum(1 for r in part if r["not_a_plant"] is None)
                        bar.update(len(part))
                        bar.set_postfix(passed=f"{100 * passed / max(plants, 1):.1f}%",
                                        **({"not_plants": len(rows) - plants}
                                           if plants < len(rows) else {}))
            finally:
                bar.close()
    finally:
        if flag:
            import logging  # the shutdown that follows is ours, not news
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            _say(progress, f"campaign {name}: interrupted by {flag.name}; closing the "
                           f"cluster, {len(rows)} of {runs} runs done")
        if client is not None:
            if flag and futures:
                client.cancel(futures)
            client.close()
        if cluster is not None:
            cluster.close()
        peak = memory.stop()
    wall = time.perf_counter() - start
    cost["transfer, scheduling and idle"] = max(0.0, n_workers * wall - compute)
    rows.sort(key=lambda r: r["run"])
    if rows:
        pq.write_table(pa.Table.from_pylist(rows), out / "runs.parquet")
    else:
        (out / "runs.parquet").unlink(missing_ok=True)
    _say(progress, f"campaign {name}: writing the report")
    return report(c, rows, out, wall, n_workers, flag, require,
                  {"cost_s": cost, "peak_rss_bytes": peak,
                   "loop": ", ".join(sorted(engines)) or "none (no run was a plant)",
                   "peak_rss_measured": "this process and its children" +
                   ("" if scheduler is None else " (not the external cluster's)"),
                   "worker_peak_rss_bytes": max(worker_rss, default=0)})
