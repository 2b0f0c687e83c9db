"""What a campaign's rows say: the success rate's exact bound, the quantities that were
sampled, and where the failed runs are (the failure region)."""
from __future__ import annotations

from typing import Any

import numpy as np


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) two-sided interval of a success rate k / n."""
    from scipy.stats import beta
    a = 1.0 - level
    lo = float(beta.ppf(a / 2, k, n - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(1 - a / 2, k + 1, n - k)) if k < n else 1.0
    return lo, hi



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
