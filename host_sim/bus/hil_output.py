"""The files of a HIL run: the signals as CSV, the summary as JSON and the figure."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from host_sim.bus.channel import where_measured
from host_sim.bus.hil_result import HilResult, summary
from host_sim.support.atomic import savefig_atomic, savetxt_atomic, write_text_atomic


def plant_units(params: dict) -> dict[str, str]:
    """The figure's names and bracketed units from a design's meta.units (PARAMS.json);
    the paper plant's when the file has none."""
    meta = params.get("meta")
    units = meta.get("units") if isinstance(meta, dict) else None
    if not isinstance(units, dict):
        return {"S": " [m/s]", "x1": " [m]", "u": " [N]", "x1_name": "x1", "u_name": "u"}

    def br(u: str) -> str:
        return f" [{u}]" if u else ""
    return {"S": br(str(units["S"])), "x1": br(str(units["states"][0]["unit"])),
            "u": br(str(units["input"]["unit"])), "x1_name": str(units["states"][0]["name"]),
            "u_name": str(units["input"]["name"])}


def plot_result(r: HilResult, out: Path) -> Path:
    """S against S_LIM, tracking, command and the g estimate (from telemetry) of a HIL run.
    Real time: on the firmware's clock (FW_SYNC), with the periods whose sample was not
    controlled marked; lockstep: on the plant's time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from host_sim.report.plots import draw_s_lim  # matplotlib: loaded when a figure is drawn
    s_lim = float(r.params["s_lim"])
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    realtime = r.fw_t is not None and r.controlled is not None
    t = r.fw_t if realtime and r.fw_t is not None else r.t
    axes[0].plot(t, r.s(), lw=0.9, label="S")
    draw_s_lim(axes[0], s_lim)
    units = plant_units(r.params)
    axes[0].set_ylabel(f"S (plant side){units['S']}")
    axes[0].set_title(f"HIL {r.mode}, {r.case}: {r.firmware.get('where', where_measured())}")
    axes[1].plot(t, r.x[:, 0], lw=0.9, label=units["x1_name"])
    axes[1].plot(t, r.yd[:, 0], lw=0.9, ls="--", label="y_d")
    axes[1].set_ylabel(f"{units['x1_name']}{units['x1']}")
    axes[2].plot(t, r.u, lw=0.8, label=units["u_name"])
    axes[2].set_ylabel(f"u (FW_ACTUATOR){units['u']}")
    if realtime and r.controlled is not None and np.any(~r.controlled):
        miss = t[~r.controlled]
        for ax in axes[:3]:
            ax.plot(miss, np.full(miss.shape, ax.get_ylim()[0]), "|", color="r", ms=8,
                    label=f"not controlled ({miss.size} periods)")
    for ax in axes[:3]:
        ax.legend(fontsize=8, loc="upper right")
    tg = [(m.get("fw_t", math.nan), m["Value"]) for m in r.telemetry
          if m["name"] == "FW_TLM_THETA" and m.get("Net") == 1 and m.get("Index") == 0]
    if tg:  # placed by FW_TLM_TIME, on the axis the rest is drawn on
        axes[3].plot([a for a, _ in tg], [b for _, b in tg], ".", ms=2, label="theta_g")
        axes[3].legend(fontsize=8, loc="upper right")
    axes[3].set_ylabel("theta_g (FW_TLM_THETA)")
    axes[3].set_xlabel("t [s], the firmware's clock (FW_SYNC, FW_TLM_TIME)" if realtime else
                       "t [s], plant time (telemetry placed by FW_TLM_TIME)")
    fig.tight_layout()
    path = out / f"{r.stem}.png"
    savefig_atomic(fig, path, dpi=100)
    plt.close(fig)
    return path


def save_result(r: HilResult, out: Path) -> None:
    """Write the signals CSV and a JSON summary of a HIL run."""
    n = r.x.shape[1]
    header = (["t"] + [f"x{i + 1}" for i in range(n)] + [f"yd{i}" for i in range(n + 1)]
              + ["u", "status", "latency_s", "plant_late_s", "fw_t", "controlled"])
    nan = np.full(len(r.t), np.nan)
    data = np.column_stack([r.t, r.x, r.yd, r.u, r.status, r.latency_s, r.plant_late_s,
                            r.fw_t if r.fw_t is not None else nan,
                            r.controlled if r.controlled is not None else nan])
    savetxt_atomic(out / f"{r.stem}.csv", data, delimiter=",", header=",".join(header),
                   comments="", fmt="%.9g")
    write_text_atomic(out / f"{r.stem}.json", json.dumps(summary(r), indent=1) + "\n")
    if len(r.t):
        plot_result(r, out)

