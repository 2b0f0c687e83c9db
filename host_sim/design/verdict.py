"""What a design's SIL run says: its figures, the design's last line, and when the target is
missed, which cause dominates and what to change.

The causes, each tested on the nominal SIL run after the transient (docs/your-plant.md,
"When the target is missed"):

- actuator saturation: the magnitude limit held u in more than SATURATED_PCT % of the periods;
- Ts too slow for k_s: the discrete reaching step S(k+1) = (1 - Ts k_s g/g_hat) S(k) of the
  continuous term is stable only while Ts k_s max(g / g_hat_min) < 2 and monotone below 1;
  above MARGIN_MAX the law overshoots every sample;
- adaptation too slow: the error was still falling (the RMS e of the window's last quarter is
  below CONVERGING of its first quarter's), so the run ended before the estimates settled;
- boundary layer too wide: inside |S| <= S_LIM the error obeys S = (d/dt + lambda)^(n-1) e, so
  it can reach S_LIM / lambda^(n-1) (Slotine and Li, Applied Nonlinear Control, 7.1); when
  that exceeds the target the switching term lets the error stay above it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from host_sim.report.metrics import chatter
from host_sim.sil.params import actuator_range
from host_sim.sil.runner import RunResult

MAG_LIMIT = 0x02         # CTL_FLAG_MAG_LIMIT (firmware/control/ctl.h)
SLEW_LIMIT = 0x04        # CTL_FLAG_SLEW_LIMIT
SATURATED_PCT = 5.0      # a saturated share above this is a cause
MARGIN_MAX = 1.0         # Ts k_s max(g / g_hat_min) above this is a cause
CONVERGING = 0.5         # last quarter's RMS e below this share of the first's: still adapting


@dataclass
class RunFigures:
    """The figures of a design's SIL run, after the transient unless said."""

    rms_e: float
    peak_s_ratio: float         # peak |S| / S_LIM
    saturated_pct: float        # periods with the magnitude limit active, %
    slew_limited_pct: float     # periods with the slew limit active, %
    tv_u_per_s: float           # total variation of u per second
    u_lo: float                 # smallest u of the whole run
    u_hi: float                 # largest u of the whole run
    rms_e_first_quarter: float
    rms_e_last_quarter: float


def run_figures(r: RunResult, transient_s: float) -> RunFigures:
    """The figures of one SIL run; 'after' means t >= transient_s."""
    after = r.t >= transient_s
    if not np.any(after):
        after = np.ones_like(r.t, dtype=bool)
    e = (r.x[:, 0] - r.yd[:, 0])[after]
    s = r.col("S")[after]
    flags = r.col("flags")[after].astype(int)
    u_all = r.col("u")
    quarter = max(len(e) // 4, 1)
    seconds = float(r.t[after][-1] - r.t[after][0]) if np.sum(after) > 1 else 0.0
    return RunFigures(
        rms_e=float(np.sqrt(np.mean(e**2))),
        peak_s_ratio=float(np.max(np.abs(s)) / float(r.params["s_lim"])),
        saturated_pct=float(100.0 * np.mean((flags & MAG_LIMIT) != 0)),
        slew_limited_pct=float(100.0 * np.mean((flags & SLEW_LIMIT) != 0)),
        tv_u_per_s=chatter(r.col("u")[after], r.col("u_sw")[after], seconds)["tv_u_per_s"],
        u_lo=float(np.min(u_all)), u_hi=float(np.max(u_all)),
        rms_e_first_quarter=float(np.sqrt(np.mean(e[:quarter] ** 2))),
        rms_e_last_quarter=float(np.sqrt(np.mean(e[-quarter:] ** 2))))


def discrete_margin(params: dict[str, Any], g_ratio: float) -> float:
    """Ts k_s max(g / g_hat_min): the continuous term's reaching factor per sample, g_ratio
    the largest true g over the smallest estimate Omega_delta allows at the same state
    (designer.g_ratio_max; for a bias-only g, g_max over the band's lower edge, kept at
    least g_m by the law's (20)-(21))."""
    return float(params["ts_s"]) * float(params["k_s"]) * g_ratio


def layer_bound(params: dict[str, Any]) -> float:
    """S_LIM / lambda^(n-1): how large e can stay while |S| <= S_LIM (for n = 1, e = S)."""
    n = int(params["order"])
    lam = float(params["lambda"])
    return float(params["s_lim"]) / lam ** (n - 1) if n > 1 else float(params["s_lim"])


def causes(params: dict[str, Any], fig: RunFigures, target: float, g_ratio: float,
           unit: str = "") -> list[str]:
    """Why a target was missed, the dominant cause first, each with what to change."""
    out: list[str] = []
    u_min, u_max = actuator_range(params)
    if fig.saturated_pct > SATURATED_PCT:
        out.append(f"actuator saturation: u was at a limit of [{u_min:g}, {u_max:g}] in "
                   f"{fig.saturated_pct:.1f} % of the periods after the transient; the "
                   "reference asks for more than the actuator gives: lower the reference's "
                   "amplitude or frequency, or raise u_max if the actuator allows it")
    margin = discrete_margin(params, g_ratio)
    if margin > MARGIN_MAX:
        k_s = float(params["k_s"])
        out.append(f"Ts too slow for k_s: Ts k_s max(g/g_hat_min) = {margin:.3g} > "
                   f"{MARGIN_MAX:g}, so the continuous term overshoots every sample: "
                   f"k_s <= {k_s * MARGIN_MAX / margin * 0.5:.3g} (half the limit) or a "
                   f"shorter ts_s")
    if fig.rms_e_last_quarter < CONVERGING * fig.rms_e_first_quarter:
        out.append(f"adaptation too slow: the RMS e fell from {fig.rms_e_first_quarter:.3g} "
                   f"to {fig.rms_e_last_quarter:.3g} {unit} between the first and last "
                   "quarter of the window, so the estimates had not settled: raise gamma_f "
                   "(the gain check says how far), or lengthen duration_s and transient_s")
    bound = layer_bound(params)
    if bound > target:
        n = int(params["order"])
        lam = float(params["lambda"])
        need = target * lam ** (n - 1) if n > 1 else target
        out.append(f"boundary layer too wide for the target: |S| <= S_LIM lets e reach "
                   f"S_LIM/lambda^(n-1) = {bound:.3g} {unit} > {target:g}: s_lim <= "
                   f"{need:.3g} with phi = s_lim/10, or a larger lambda")
    if not out:
        out.append("no single cause stands out: the RMS e after the transient "
                   f"({fig.rms_e:.3g} {unit}) is above the target with u unsaturated and S "
                   "inside its layer; check the plant file's ranges and the fit error")
    return out


def last_line(name: str, met: bool, fig: RunFigures, target: float, unit: str,
              u_range: tuple[float, float]) -> str:
    """design NAME: target met|missed (RMS e = E UNIT <= T), peak |S|/S_LIM P, saturated S %,
    u in [a, b] of [u_min, u_max] ('>' in place of '<=' when missed)."""
    unit_part = f" {unit}" if unit else ""
    return (f"design {name}: target {'met' if met else 'missed'} (RMS e = {fig.rms_e:.3g}"
            f"{unit_part} {'<=' if met else '>'} {target:g}), peak |S|/S_LIM "
            f"{fig.peak_s_ratio:.3g}, saturated {fig.saturated_pct:.1f} %, u in "
            f"[{fig.u_lo:.4g}, {fig.u_hi:.4g}] of [{u_range[0]:g}, {u_range[1]:g}]")
