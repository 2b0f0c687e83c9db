"""Figures of merit of a run: the numbers the paper's claims are judged by."""
from __future__ import annotations

from typing import Any

import numpy as np

from host_sim.sil.runner import RunResult


def run_metrics(r: RunResult, transient_s: float) -> dict[str, Any]:
    """Metrics of one run; 'after' means t >= transient_s."""
    s = r.col("S")
    after = r.t >= transient_s
    s_after = s[after]
    s_lim = float(r.params["s_lim"])
    e = r.x[:, 0] - r.yd[:, 0]
    above = np.abs(s_after) > s_lim
    peak_after = float(np.max(np.abs(s_after))) if s_after.size else float("nan")
    u = r.col("u")
    pulse: dict[str, float] = {}
    if "pulse_plateau_s" in r.extra:
        lo, hi = r.extra["pulse_plateau_s"]
        plateau = (r.t >= lo) & (r.t < hi)
        s_p = np.abs(s[plateau])
        pulse = {"pulse_median_abs_S": float(np.median(s_p)), "pulse_peak_abs_S": float(s_p.max()),
                 "pulse_p95_abs_S": float(np.percentile(s_p, 95)),
                 **chatter(u[plateau], r.col("u_sw")[plateau], hi - lo)}
    return {
        "case": r.case,
        "title": r.title,
        "adapt": bool(r.params["adapt"]),
        "switching": bool(r.params["switching"]),
        "switching_mode": str(r.params.get("switching_mode", "discrete")),
        "rms_S": float(np.sqrt(np.mean(s_after**2))),
        "peak_abs_S_after_transient": peak_after,
        "above_s_lim_by": max(peak_after - s_lim, 0.0),
        "steps_above_s_lim": int(np.sum(above)),
        "rms_e": float(np.sqrt(np.mean(e[after] ** 2))),
        "peak_abs_u": float(np.max(np.abs(u))),
        "theta_g_final": [float(v) for v in r.theta("g")[-1]],
        "theta_f_final": [float(v) for v in r.theta("f")[-1]],
        "theta_f_initial": [float(v) for v in r.params["f"]["theta0"]],
        "theta_g_initial": [float(v) for v in r.params["g"]["theta0"]],
        "counters": dict(r.counters),
        "wall_s": r.wall_s,
        **pulse,
    }


def chatter(u: np.ndarray, u_sw: np.ndarray, seconds: float) -> dict[str, float]:
    """Chatter as numbers: the total variation of u per second, sum |u(k) - u(k-1)| / T, and
    the share of periods in which u_sw changes sign (its sign, with 0 for off: the relay's
    on/off counts)."""
    sign = np.sign(u_sw)
    return {"tv_u_per_s": float(np.sum(np.abs(np.diff(u))) / seconds) if seconds > 0 else 0.0,
            "u_sw_sign_changes_pct": float(100.0 * np.mean(sign[1:] != sign[:-1]))
            if len(sign) > 1 else 0.0}


def mode_line(case: str, mode: str, m: dict[str, Any], s_lim: float) -> str:
    """The line make paper prints for one switching mode of a pulse case."""
    return (f"{case}[{mode}]: peak |S| / S_LIM = {m['peak_abs_S_after_transient'] / s_lim:.3f}, "
            f"steps above S_LIM = {m['steps_above_s_lim']}, TV(u) = {m['tv_u_per_s']:.1f} per s, "
            f"u_sw sign changes = {m['u_sw_sign_changes_pct']:.1f} %")


def markdown_table(rows: list[dict[str, Any]], s_lim: float) -> str:
    """The metrics as a Markdown table."""
    head = ("| case | adapt | switching | RMS S | peak abs S | above S_LIM by | steps above S_LIM "
            "| RMS e | peak abs u | final theta_g | clamps f/g | switching steps "
            "| limited steps |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for m in rows:
        c = m["counters"]
        lines.append(
            f"| {m['case']} | {'yes' if m['adapt'] else 'no'} | "
            f"{'yes' if m['switching'] else 'no'} | {m['rms_S']:.4f} | "
            f"{m['peak_abs_S_after_transient']:.4f} | {m['above_s_lim_by']:.4f} | "
            f"{m['steps_above_s_lim']} | {m['rms_e']:.5f} | {m['peak_abs_u']:.2f} | "
            f"{', '.join(f'{v:.3f}' for v in m['theta_g_final'])} | "
            f"{c['clamps_f']}/{c['clamps_g']} | {c['switching_steps']} | "
            f"{c['mag_limited_steps'] + c['slew_limited_steps']} |")
    note = (f"\nS_LIM = {s_lim}. RMS and peaks are taken after the transient; 'limited steps' "
            "counts periods in which the magnitude or slew limit was active.\n")
    return head + "\n".join(lines) + "\n" + note
