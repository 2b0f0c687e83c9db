"""Benchmarks (figures printed, never asserted): SIL run of the paper scenario, numpy law."""
from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from host_sim.sil import scenario
from host_sim.sil.native import SilController
from host_sim.sil.numpy_law import NumpyController
from host_sim.sil.runner import run_case
from host_sim.support.paths import CAMPAIGNS


def _time_law(factory, params: dict, inputs) -> float:
    """Seconds to step a controller over recorded (t_us, x, yd) inputs."""
    ctl = factory(params)
    start = time.perf_counter()
    for t_us, x, yd in inputs:
        ctl.step(t_us, x, yd)
    return time.perf_counter() - start


def main(scenario_path: Path, repeat: int = 3, campaign_runs: int = 10_000,
         scaling_runs: int = 4_000) -> int:
    """Print the SIL and numpy figures for the scenario's adapt_sw case (or its first case)."""
    sc = scenario.load(scenario_path)
    names = [c.name for c in sc.cases]
    case = sc.case("adapt_sw") if "adapt_sw" in names else sc.cases[0]
    walls = []
    r = None
    for _ in range(max(repeat, 1)):
        r = run_case(sc, case, SilController)
        walls.append(r.wall_s)
    assert r is not None
    best = min(walls)
    print(f"SIL closed loop ({sc.name}/{case.name}, {sc.duration_s:g} s at Ts = "
          f"{r.params['ts_s'] * 1e3:g} ms, {len(r.t)} steps, RK4 x{sc.substeps}): "
          f"best {best:.2f} s wall of {len(walls)}, real-time factor {sc.duration_s / best:.1f}x")
    ts_us = int(round(r.params["ts_s"] * 1e6))
    inputs = [(k * ts_us, list(r.x[k]), list(r.yd[k])) for k in range(len(r.t))]
    t_c = min(_time_law(SilController, r.params, inputs) for _ in range(repeat))
    t_np = min(_time_law(NumpyController, r.params, inputs) for _ in range(repeat))
    n = len(inputs)
    print(f"law alone, stepped from Python over the same {n} inputs: firmware via ctypes "
          f"{t_c / n * 1e6:.2f} us/step, numpy {t_np / n * 1e6:.2f} us/step, "
          f"numpy/firmware-via-ctypes ratio {t_np / t_c:.1f}x (see ctl_bench above for the "
          "firmware step without the Python call)")
    campaign_bench(best / sc.duration_s, campaign_runs, scaling_runs)
    return 0


def _draws(c: dict, runs: int) -> tuple[Any, list[dict]]:
    """The campaign's own draws of its first `runs` runs, and its setup."""
    from host_sim.campaign import draws
    sc, case, model, params = draws.setup(c)
    base_x0 = [float(v) for v in sc.plant.get("x0", [0.0] * model.order)]
    return (sc, case, model, params), [draws.sample(c, model, base_x0, i) for i in range(runs)]


def c_loop_ns(c: dict, runs: int = 200, repeat: int = 3) -> float:
    """Nanoseconds per run-step of the chunk kernel alone (tools/c/ctl_chunk.c: ctl_step and
    the compiled plant's RK4, one process, no Dask, no draws), the best of `repeat`: the C
    loop limit of one core."""
    import numpy as np

    from host_sim.sil.batch import run_batch
    (sc, case, model, params), ds = _draws(c, runs)
    amp = np.asarray(sc.reference.get("amplitude", []), dtype=float)
    best = float("inf")
    for _ in range(max(1, repeat)):
        b = run_batch(sc, case, model, [d["values"] for d in ds], params=params,
                      x0=np.array([d["x0"] for d in ds]),
                      noise_seeds=[d["noise_seed"] or 0 for d in ds],
                      dist_scale=np.array([d["scale"] for d in ds]),
                      amplitudes=np.array([amp * d["reference_scale"] for d in ds]),
                      keep=False, engine="compiled")
        best = min(best, b.seconds["compiled loop"] / (runs * b.metrics.steps) * 1e9)
    return best


def campaign_bench(sil_s_per_sim_s: float, runs: int = 10_000, scaling_runs: int = 4_000,
                   duration_s: float = 20.0) -> None:
    """The paper campaign at paper length on the embedded cluster: scaling_runs on 1 and on
    2 workers (the speed-up), then runs on 2 workers (issue 11's goal), each beside the numba
    baseline (host_sim.bench.numba_baseline) on the same draws and as many threads, and the
    C loop limit (c_loop_ns, times the workers); the cost split and peak resident memory."""
    import tempfile

    from host_sim.bench import numba_baseline
    from host_sim.campaign import draws, engine
    c = draws.load(CAMPAIGNS / "paper.toml")
    c.update(duration_s=duration_s)
    limit_ns = c_loop_ns(c)
    print(f"campaign C loop limit: {limit_ns:.0f} ns per run-step on one core (ctl_step and "
          "the compiled plant's RK4, no Dask)", flush=True)
    rates = {}
    for n_runs, workers in ((scaling_runs, 1), (scaling_runs, 2), (runs, 2)):
        if n_runs <= 0:
            continue
        c.update(runs=n_runs, duration_s=duration_s, worst=0)
        steps = n_runs * int(round(duration_s / 0.001))
        with tempfile.TemporaryDirectory() as tmp:
            s = engine.run(c, Path(tmp), workers=workers, progress=False)
        w = s["wall_s"]
        rates[(n_runs, workers)] = n_runs / w
        (sc, _, _, params), ds = _draws(c, n_runs)
        _, _, w_nb = numba_baseline.run(params, sc, ds, duration_s, workers)
        limit = steps * limit_ns * 1e-9 / workers
        print(f"campaign: {n_runs} runs of {duration_s:g} s in {w:.1f} s ({n_runs / w:.1f} "
              f"runs/s, {steps / w:.3g} controller steps/s), workers {workers}, vs numba "
              f"{w_nb / w:.1f}x, vs C loop limit {limit / w:.1f}x", flush=True)
        one_run = sil_s_per_sim_s * duration_s * n_runs  # the same runs one by one in SIL
        print(f"campaign: numba baseline {w_nb:.1f} s on {workers} threads, the one-run SIL "
              f"would take {one_run:.0f} s; loops in {s.get('loop', '?')}", flush=True)
        print("campaign cost split (s, summed over the workers): " + ", ".join(
            f"{k} {v:.1f}" for k, v in s["cost_s"].items()), flush=True)
        print(f"campaign peak resident memory: {s['peak_rss_bytes'] / 2**20:.0f} MiB in all "
              f"processes together (largest worker {s['worker_peak_rss_bytes'] / 2**20:.0f} "
              "MiB)", flush=True)
    if (scaling_runs, 1) in rates and (scaling_runs, 2) in rates:
        print(f"campaign speed-up from 1 to 2 workers ({scaling_runs} runs): "
              f"{rates[(scaling_runs, 2)] / rates[(scaling_runs, 1)]:.2f}x", flush=True)
