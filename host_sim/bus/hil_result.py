"""What a HIL run measured: its per-period log (PeriodLog), the result (HilResult) and its
figures (summary): controlled periods, latencies, the plant's answer times, its CPU share,
the firmware's own counters."""
from __future__ import annotations

from dataclasses import dataclass, field
from math import comb
from typing import TYPE_CHECKING, Any

import numpy as np

from host_sim.bus.channel import where_measured
from host_sim.bus.protocol import STATUS_BITS, Actuator

if TYPE_CHECKING:
    from host_sim.bus.node import PlantNode


@dataclass
class HilResult:
    """A HIL run's log, one row per plant period."""

    case: str
    mode: str
    params: dict[str, Any]
    t: np.ndarray
    x: np.ndarray
    yd: np.ndarray
    u: np.ndarray
    status: np.ndarray
    latency_s: np.ndarray          # state frame sent -> matching actuator frame received
    plant_late_s: np.ndarray       # real time: FW_SYNC received -> sample sent, per period
    controlled: np.ndarray | None = None  # real time: the period's sample was controlled
    fw_t: np.ndarray | None = None        # real time: the firmware's clock at the period's
    #                                       FW_SYNC, s since the first (the figures' axis)
    telemetry: list[dict] = field(default_factory=list)
    firmware: dict[str, Any] = field(default_factory=dict)
    lost_sync: int = 0
    bad_sync: int = 0
    plant_cpu: float = 0.0
    rt_settings: dict[str, str] = field(default_factory=dict)
    startup_resends: int = 0
    outages: int = 0
    missed_deadlines: int = 0
    wall_s: float = 0.0
    bus_logs: list[str] = field(default_factory=list)
    steps_planned: int = 0
    interrupted: str | None = None   # the signal's name when a signal ended the run early
    region: list[tuple[str, float, float]] | None = None  # the plant file's (name, lo, hi)

    @property
    def stem(self) -> str:
        """File name stem: <case>_<mode>, with '.partial' for an interrupted run."""
        return f"{self.case}_{self.mode}" + (".partial" if self.interrupted else "")

    def s(self) -> np.ndarray:
        """S = e' + lambda e (n = 2) or its order-n form, from the plant's own view."""
        n = self.x.shape[1]
        lam = float(self.params["lambda"])
        e = self.x - self.yd[:, :n]
        return sum(comb(n - 1, i) * lam**i * e[:, n - 1 - i] for i in range(n))



class PeriodLog:
    """A run's per-period log, filled by the loops, cut to the periods run by result()."""

    def __init__(self, steps: int, n: int) -> None:
        self.t = np.zeros(steps)
        self.x = np.zeros((steps, n))
        self.yd = np.zeros((steps, n + 1))
        self.u = np.zeros(steps)
        self.status = np.zeros(steps, dtype=int)
        self.lat = np.full(steps, np.nan)
        self.late = np.zeros(steps)
        self.controlled = np.ones(steps, dtype=bool)  # real time: the firmware answered it
        self.fw_t = np.full(steps, np.nan)           # real time: firmware clock at its SYNC
        self.sync_rx = np.full(steps, np.nan)        # real time: when that SYNC arrived
        self.k = 0
        self.steps = steps
        self.interrupted: str | None = None

    def add(self, k: int, t: float, x: list[float], yd: list[float], act: Actuator | None,
            latency: float, u: float = 0.0, status: int = 0, late: float = 0.0) -> None:
        self.t[k], self.x[k], self.yd[k] = t, x, yd
        self.u[k] = act.u if act is not None else u
        self.status[k] = act.status if act is not None else status
        self.lat[k] = latency
        self.late[k] = late
        self.k = k + 1

    def result(self, plant: PlantNode, mode: str, wall: float) -> HilResult:
        k = self.k
        return HilResult(case=plant.case.name, mode=mode, params=plant.params, t=self.t[:k],
                         x=self.x[:k], yd=self.yd[:k], u=self.u[:k], status=self.status[:k],
                         latency_s=self.lat[:k], plant_late_s=self.late[:k],
                         controlled=self.controlled[:k] if mode == "realtime" else None,
                         fw_t=self.fw_t[:k] if mode == "realtime" else None,
                         telemetry=plant.telemetry, outages=plant.outages, wall_s=wall,
                         lost_sync=plant.lost_sync, bad_sync=plant.bad_sync,
                         plant_cpu=plant.plant_cpu, rt_settings=dict(plant.rt_settings),
                         startup_resends=plant.startup_resends,
                         steps_planned=self.steps, interrupted=self.interrupted)



REGION_MARGIN = 0.5  # a plant half a state's region width beyond it has left it


def region_exit(r: HilResult, region: list[tuple[str, float, float]] | None
                ) -> dict[str, Any] | None:
    """The first period whose state is outside the plant's operating region (a (name, low,
    high) per state; None: no region, no check) by more than REGION_MARGIN of its width (the
    region is where the design was made, and a disturbed run may graze its edge), or None
    when it stayed inside."""
    if region is None or not len(r.t):
        return None
    width = np.array([v[2] - v[1] for v in region])
    lo = np.array([v[1] for v in region]) - REGION_MARGIN * width
    hi = np.array([v[2] for v in region]) + REGION_MARGIN * width
    outside = (r.x < lo) | (r.x > hi)
    rows = np.flatnonzero(np.any(outside, axis=1))
    if not rows.size:
        return None
    k = int(rows[0])
    i = int(np.flatnonzero(outside[k])[0])
    return {"step": k, "t_s": float(r.t[k]), "state": f"x{i + 1}", "name": region[i][0],
            "value": float(r.x[k, i]), "region": [region[i][1], region[i][2]],
            "margin": REGION_MARGIN, "periods_outside": int(rows.size)}


def summary(r: HilResult) -> dict[str, Any]:
    """Figures of a HIL run, with where the plant left its region (r.region) if it did."""
    lat = r.latency_s[np.isfinite(r.latency_s)]
    s = r.s()
    s_lim = float(r.params["s_lim"])
    after = r.t >= (min(2.0, 0.5 * float(r.t[-1])) if len(r.t) else 0.0)
    return {
        "case": r.case, "mode": r.mode, "where": where_measured(), "steps": int(len(r.t)),
        "steps_planned": r.steps_planned, "interrupted_by": r.interrupted,
        "wall_s": r.wall_s,
        "round_trips_per_s": len(r.t) / r.wall_s if r.wall_s > 0 else None,
        "rms_S": float(np.sqrt(np.mean(s[after] ** 2))) if np.any(after) else None,
        "peak_abs_S": float(np.max(np.abs(s[after]))) if np.any(after) else None,
        "above_s_lim_by": (max(float(np.max(np.abs(s[after]))) - s_lim, 0.0)
                           if np.any(after) else None),
        "latency_ms": ({"p50": float(np.percentile(lat, 50) * 1e3),
                        "p99": float(np.percentile(lat, 99) * 1e3),
                        "max": float(np.max(lat) * 1e3)} if lat.size else None),
        "plant_late_ms": {"p50": float(np.percentile(r.plant_late_s, 50) * 1e3),
                          "p99": float(np.percentile(r.plant_late_s, 99) * 1e3),
                          "max": float(np.max(r.plant_late_s) * 1e3)} if len(r.t) else None,
        "plant_missed_deadlines": r.missed_deadlines, "outages": r.outages,
        "controlled_periods": (int(np.sum(r.controlled)) if r.controlled is not None
                               else None),
        "uncontrolled_periods_after_start": (
            int(np.sum(~r.controlled[1:])) if r.controlled is not None and len(r.t) > 1
            else None),
        "stale_faults_in_run": (int(np.sum(np.diff((r.status & STATUS_BITS["stale"]) > 0,
                                                   prepend=False) > 0))
                                if len(r.t) else 0),
        "lost_sync": r.lost_sync, "bad_sync": r.bad_sync,
        "startup_resends": r.startup_resends,
        "plant_cpu_percent": 100.0 * r.plant_cpu, "plant_rt_settings": r.rt_settings,
        "telemetry_frames": len(r.telemetry),
        "firmware": {k: v for k, v in r.firmware.items() if k != "stderr"},
        "bus_logs": r.bus_logs,
        "left_region": region_exit(r, r.region),
        "units": (r.params.get("meta") or {}).get("units")
        if isinstance(r.params.get("meta"), dict) else None,
    }
