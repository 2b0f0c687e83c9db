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


def _setup(c: dict[str, Any]) -> tuple[Any, Any, Any, dict[str, Any]]:
    """The scenario, its case, the plant file and the controller of a campaign."""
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
    params = params_mod.load(c["params"]) if c["params"] else sc.params()
    return sc, sc.case(c["case"]), model, params


def sample(c: dict[str, Any], model: Any, base_x0: list[float], index: int) -> dict[str, Any]:
    """Run index's draw: parameter values, initial state, disturbance scale, noise seed."""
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
    return {"run": index, "values": values, "x0": x0, "scale": scale, "noise_seed": seed}


def run_chunk(c: dict[str, Any], start: int, stop: int) -> list[dict[str, Any]]:
    """Runs start..stop-1 as one batch; one row (draw and metrics) per run. Runs in a worker."""
    from .batch import run_batch
    sc, case, model, params = _setup(c)
    base_x0 = [float(v) for v in sc.plant.get("x0", [0.0] * model.order)]
    draws = [sample(c, model, base_x0, i) for i in range(start, stop)]
    seeds = [d["noise_seed"] if d["noise_seed"] is not None else
             int(sc.disturbance.get("seed", 0)) for d in draws]
    b = run_batch(sc, case, model, [d["values"] for d in draws], params=params,
                  x0=np.array([d["x0"] for d in draws]), noise_seeds=seeds,
                  dist_scale=np.array([d["scale"] for d in draws]))
    s_lim, u_max = float(params["s_lim"]), float(params["actuator"]["u_max"])
    after = b.t >= sc.transient_s
    crit = c["criteria"]
    rows = []
    for i, d in enumerate(draws):
        cnt = b.counters[i]
        peak = float(np.max(np.abs(b.s[after, i]))) / s_lim if np.any(after) else 0.0
        e = b.x[after, i, 0] - b.yd[after, 0]
        limited = float(np.mean(np.abs(b.u[:, i]) >= u_max))
        clamps = cnt["clamps_f"] + cnt["clamps_g"]
        numeric = cnt["numeric_faults"]
        ok = (peak <= crit["s_factor"] and math.isfinite(peak)
              and (numeric == 0 or not crit["no_numeric_fault"])
              and (clamps == 0 or not crit["no_clamp"])
              and limited <= crit["max_limited_share"])
        rows.append({"run": d["run"], **{f"p_{k}": v for k, v in d["values"].items()},
                     **{f"x0_{j + 1}": v for j, v in enumerate(d["x0"])},
                     "dist_scale": d["scale"], "noise_seed": seeds[i],
                     "peak_S_over_S_LIM": peak,
                     "rms_e": float(np.sqrt(np.mean(e**2))) if e.size else 0.0,
                     "numeric_faults": numeric,
                     "rejected": cnt["rejected_nonfinite"] + cnt["rejected_time"] + numeric,
                     "clamps": clamps, "limited_share": limited, "passed": bool(ok)})
    return rows


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) two-sided interval of a success rate k / n."""
    from scipy.stats import beta
    a = 1.0 - level
    lo = float(beta.ppf(a / 2, k, n - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(1 - a / 2, k + 1, n - k)) if k < n else 1.0
    return lo, hi


def chunks(runs: int, workers: int) -> list[tuple[int, int]]:
    """Chunks of runs: one batch costs about the same per period whatever its size (numpy's
    per-call overhead), so chunks are as large as the workers allow, at most 200 runs (a
    batch keeps its trajectories in memory), at least two per worker once runs allow."""
    size = max(1, min(200, math.ceil(runs / (2 * max(workers, 1)))))
    return [(a, min(a + size, runs)) for a in range(0, runs, size)]


def run(c: dict[str, Any], out: Path, workers: int = 2, scheduler: str | None = None,
        progress: bool = True) -> dict[str, Any]:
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
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    interrupted = None
    n_workers = len(client.scheduler_info()["workers"])
    try:
        futures = [client.submit(run_chunk, c, a, b, pure=False)
                   for a, b in chunks(runs, n_workers)]
        bar = tqdm(total=runs, unit="run", disable=not progress, file=sys.stderr)
        try:
            for i, fut in enumerate(as_completed(futures)):
                part = fut.result()
                pq.write_table(pa.Table.from_pylist(part), parts / f"part-{i:05d}.parquet")
                rows.extend(part)
                bar.update(len(part))
                bar.set_postfix(passed=f"{100 * np.mean([r['passed'] for r in rows]):.1f}%")
        except INTERRUPTIONS as exc:
            interrupted = signal_name(exc)
        finally:
            bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - start
    rows.sort(key=lambda r: r["run"])
    if rows:
        pq.write_table(pa.Table.from_pylist(rows), out / "runs.parquet")
    summary = report(c, rows, out, wall, n_workers, interrupted)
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
    sc["disturbance"] = dist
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


def report(c: dict[str, Any], rows: list[dict[str, Any]], out: Path, wall: float,
           workers: int, interrupted: str | None) -> dict[str, Any]:
    """metrics, the success rate and its bound, figures and the worst runs' scenarios."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .atomic import savefig_atomic
    n = len(rows)
    k = sum(1 for r in rows if r["passed"])
    lo, hi = clopper_pearson(k, n) if n else (0.0, 1.0)
    worst = sorted(rows, key=lambda r: -r["peak_S_over_S_LIM"])[: int(c["worst"])]
    wdir = output_dir(out / "worst")
    for r in worst:
        _replay_scenario(c, r, wdir / f"run-{r['run']:06d}.toml")
    params = sorted({key for r in rows for key in r if key.startswith("p_")})
    if rows:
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
        axes[0][1].set_xlabel("RMS e after the transient [units of y]")
        axes[0][1].set_ylabel("runs")
        for j, p in enumerate(params, start=1):
            v = np.array([r[p] for r in rows])
            for col, (metric, label) in enumerate(((peak, "peak |S| / S_LIM [1]"),
                                                   (rms, "RMS e"))):
                ax = axes[j][col]
                ax.scatter(v[passed], metric[passed], s=4, label="passed")
                ax.scatter(v[~passed], metric[~passed], s=6, color="r", label="failed")
                ax.set_xlabel(f"{p[2:]} (sampled)")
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
    stopped = f" (interrupted by {interrupted})" if interrupted else ""
    md = [f"# Campaign {c['name']}\n",
          f"- {n} of {c['runs']} runs{stopped}, {k} passed: success rate "
          f"{100 * k / max(n, 1):.2f}%, Clopper-Pearson 95% "
          f"[{100 * lo:.2f}%, {100 * hi:.2f}%]",
          f"- {wall:.1f} s wall on {workers} workers",
          f"- criteria: {c['criteria']}",
          f"- worst runs (replay with `python -m host_sim run worst/run-N.toml`): "
          f"{', '.join(str(r['run']) for r in worst)}", "", "![campaign](campaign.png)", ""]
    write_text_atomic(out / "report.md", "\n".join(md))
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary
