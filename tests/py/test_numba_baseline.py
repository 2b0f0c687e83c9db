"""The bench's numba baseline (host_sim.bench.numba_baseline) is the campaign's closed loop:
without noise its runs give the project's RMS e to float32 rounding (issue 23 measured a
user's numba script at 4e-5 relative), so `make bench`'s "vs numba" ratio compares the same
work."""
from __future__ import annotations

import copy

import numpy as np

from host_sim.bench import numba_baseline
from host_sim.campaign import draws
from host_sim.sil.batch import run_batch
from host_sim.support.paths import CAMPAIGNS


def test_the_numba_baseline_runs_the_campaign_s_loop() -> None:
    c = draws.load(CAMPAIGNS / "paper.toml")
    c.update(runs=6, duration_s=6.0)
    sc, case, model, params = draws.setup(c)
    sc.duration_s, sc.transient_s = 6.0, 2.0
    base_x0 = [float(v) for v in sc.plant["x0"]]
    ds = [draws.sample(c, model, base_x0, i) for i in range(6)]
    peak, rms, wall = numba_baseline.run(params, sc, ds, 6.0, 1, noise=False)
    quiet = copy.deepcopy(sc)
    quiet.disturbance = {**sc.disturbance, "noise": 0.0, "measurement_noise": []}
    amp = np.asarray(sc.reference["amplitude"])
    b = run_batch(quiet, case, model, [d["values"] for d in ds], params=params,
                  x0=np.array([d["x0"] for d in ds]),
                  dist_scale=np.array([d["scale"] for d in ds]),
                  amplitudes=np.array([amp * d["reference_scale"] for d in ds]), keep=False)
    ours = np.sqrt(b.metrics.sum_e2 / b.metrics.n_after)
    assert len({round(float(v), 6) for v in ours}) == 6  # six different runs compared
    assert np.max(np.abs(rms - ours) / ours) < 1e-4
    assert np.max(np.abs(peak - b.metrics.peak_s) / b.metrics.peak_s) < 1e-3
    assert wall > 0
