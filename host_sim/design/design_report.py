"""The design report a control engineer reads (NAME_design.md): the verdict and its figures
in the plant's units, the causes of a missed target, the boxes and gains, the checks."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

from host_sim.sil.params import actuator_range

if TYPE_CHECKING:
    from host_sim.plant.plantfile import PlantModel


def _unit(u: str) -> str:
    return f" {u}" if u else ""


def _box_rows(params: dict[str, Any]) -> list[str]:
    """One row per network: neurons, the box's extent, delta and gamma."""
    rows = ["| network | neurons | weights | box lower (min) | box upper (max) | delta | gamma |",
            "|---|---|---|---|---|---|---|"]
    for name in ("f", "g"):
        net = params[name]
        gamma = net["gamma"]
        gamma_s = f"{gamma:g}" if not isinstance(gamma, list) else \
            f"{min(gamma):g} .. {max(gamma):g}"
        rows.append(f"| {name} | {len(net['centres'])} | {len(net['lower'])} | "
                    f"{min(net['lower']):.4g} | {max(net['upper']):.4g} | "
                    f"{float(net['delta']):.3g} | {gamma_s} |")
    return rows


def _operating_point(op: dict[str, Any], u_unit: str) -> str:
    """The linearised check's line."""
    how = "sympy's derivatives" if op["exact"] else "a secant (f or g has no derivative there)"
    return (f"- linearised at x = {[float(f'{v:.4g}') for v in op['x']]} (x1's centre, at rest) "
            f"held by u = {op['u']:.4g}{_unit(u_unit)}: open-loop poles {op['poles_1_per_s']} "
            f"1/s ({how}); fastest pole x Ts = {op['fastest_pole_ts']:.3g}, lambda Ts = "
            f"{op['lambda_ts']:.3g}")


def _rule_rows(params: dict[str, Any]) -> list[str]:
    """The values the design rules chose (host_sim.design.rules), with the rule."""
    rules = params["meta"].get("rules") or {}
    if not rules:
        return []
    rows = ["What the design rules chose (the plant file did not say):", "",
            "| value | rule |", "|---|---|"]
    rows += [f"| {k} | {v} |" for k, v in rules.items()]
    return rows + [""]


def report_markdown(model: PlantModel, p: dict[str, Any], s: dict[str, Any], run_png: str,
                    g_png: str) -> str:
    """The report's Markdown from the design's PARAMS.json p and summary s (designer.design)."""
    y = model.spec.states[0]
    u = model.spec.input
    u_min, u_max = actuator_range(p)
    met = s["target_met"]
    meta = p["meta"]
    md = [f"# Design of {model.name} (order {model.order})", "",
          f"Source: {model.spec.source}", "",
          f"`{s['line']}`", "",
          "## The nominal SIL run, after the transient", "",
          "| figure | value |", "|---|---|",
          f"| target | {model.spec.target.text}: **{'met' if met else 'missed'}** |",
          f"| RMS e ({y.name}) | {s['rms_e']:.3g}{_unit(y.unit)} |",
          f"| peak abs S / S_LIM | {s['peak_abs_S_over_s_lim']:.3g} |",
          f"| saturated (magnitude limit) | {s['saturated_pct']:.1f} % of the periods |",
          f"| slew limited | {s['slew_limited_pct']:.1f} % of the periods |",
          f"| TV(u) | {s['tv_u_per_s']:.4g}{_unit(u.unit)} per s |",
          f"| {u.name} over the whole run | [{s['u_range'][0]:.4g}, {s['u_range'][1]:.4g}]"
          f"{_unit(u.unit)} of [{u_min:g}, {u_max:g}] |", ""]
    if not met:
        md += ["## Why the target was missed (the dominant cause first)", "",
               *[f"{i + 1}. {c}" for i, c in enumerate(s["causes"])], ""]
    md += ["## Gains and boxes", "",
           "| gain | value |", "|---|---|",
           f"| Ts | {p['ts_s']:g} s |", f"| lambda | {p['lambda']:g} 1/s |",
           f"| k_s | {p['k_s']:g} 1/s |", f"| Phi | {p['phi']:g} |",
           f"| S_LIM | {p['s_lim']:g} |", f"| g_m | {p['g_m']:.4g} |",
           f"| D, D_f, D_g | {p['d']:g}, {p['d_f']:g}, {p['d_g']:g} |",
           f"| switching mode | {p['switching_mode']} |",
           f"| u range, slew | [{u_min:g}, {u_max:g}]{_unit(u.unit)}, "
           f"{p['actuator']['slew_per_s']:g}"
           f"{_unit(u.unit)}/s |", "",
           *_box_rows(p), "",
           *_rule_rows(p), "## Checks", "",
           f"- fit of f at {meta['train_at']}: RMS error {s['fit_rms_error']:.3g}, max "
           f"{s['fit_max_error']:.3g} (largest |f| {s['f_scale']:.3g})",
           (f"- g in [{meta['g_range'][0]:.4g}, {meta['g_range'][1]:.4g}] over the region and "
            "the ranges" if meta.get("input_sign", 1) > 0 else
            f"- g < 0 over the region and the ranges: -g in [{meta['g_range'][0]:.4g}, "
            f"{meta['g_range'][1]:.4g}]; the design is for v = -u (actuator.input_sign = -1): "
            "the firmware sends u = -v, u_c and u_sw are in v, u and its range in u"),
           _operating_point(s["operating_point"], model.spec.input.unit),
           f"- discrete-time margin Ts k_s max(g/g_hat_min) = {s['discrete_margin']:.3g} "
           "(below 1: the continuous term does not overshoot a sample)",
           f"- boundary-layer bound S_LIM/lambda^(n-1) = {s['layer_bound']:.3g}"
           f"{_unit(y.unit)} against the target {model.spec.target.rms_e_max:g}",
           *[f"- warning: {w}" for w in s["warnings"]], "",
           f"![{model.name}: the nominal run]({run_png})", "",
           f"![{model.name}: g and its estimate]({g_png})", ""]
    return "\n".join(md)
