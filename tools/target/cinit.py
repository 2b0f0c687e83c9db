"""C initializers for the MCU images: parameters and configuration as C source.

The MCU has no file system, so PARAMS.json is compiled in. Every float is written as the
literal that parses to exactly the float32 the host build uses.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def f32(v: float) -> str:
    """A C float literal that parses to exactly np.float32(v)."""
    x = np.float32(v)
    if not np.isfinite(x):
        raise ValueError(f"non-finite value {v} cannot go into a C initializer")
    text = f"{float(x):.9g}"
    if not any(ch in text for ch in ".en"):
        text += ".0"  # "0f" is not a C float literal
    return text + "f"


def arr(values: Sequence[float], width: int) -> str:
    """A brace list of width float literals, zero-padded."""
    if len(values) > width:
        raise ValueError(f"{len(values)} values do not fit an array of {width}")
    vals = [f32(v) for v in values] + ["0.0f"] * (width - len(values))
    return "{" + ", ".join(vals) + "}"


def lst(values: Sequence[float]) -> str:
    """A brace list of the values (C zero-fills the rest of the array)."""
    return "{" + ", ".join(f32(v) for v in values) + "}" if len(values) else "{0.0f}"


def net_init(net: dict[str, Any], order: int) -> str:
    """An rbf_net_params_t initializer from a PARAMS.json network section."""
    h = len(net["centres"])
    sig = [[s] * order if not isinstance(s, list) else s for s in net["sigma"]]
    gam = net["gamma"] if isinstance(net["gamma"], list) else [net["gamma"]] * (h + 1)
    rows = lambda m: "{" + ", ".join(arr(r, 4) for r in m) + "}" if m else "{{0}}"  # noqa: E731
    return (f"{{.n_neurons = {h}U, .centre = {rows(net['centres'])}, .sigma = {rows(sig)}, "
            f".theta0 = {lst(net['theta0'])}, .lower = {lst(net['lower'])}, "
            f".upper = {lst(net['upper'])}, .gamma = {lst(gam)}, "
            f".delta = {f32(net['delta'])}}}")


def ctl_params_fields(p: dict[str, Any]) -> list[str]:
    """The designated initializers of a ctl_params_t."""
    a = p["actuator"]
    aw = {"freeze": "CTL_ANTIWINDUP_FREEZE", "uc": "CTL_ANTIWINDUP_UC",
          "none": "CTL_ANTIWINDUP_NONE"}[a.get("antiwindup", "freeze")]
    fields = [f".order = {p['order']}U"] + [f".{k} = {f32(p[k])}" for k in
              ("ts_s", "lambda", "k_s", "phi", "s_lim", "g_m", "d", "d_f", "d_g")]
    fields += [f".adapt = {'true' if p['adapt'] else 'false'}",
               f".switching = {'true' if p['switching'] else 'false'}",
               f".input_sign = {f32(a.get('input_sign', 1))}",
               f".u_min = {f32(a.get('u_min', -a['u_max']))}", f".u_max = {f32(a['u_max'])}",
               f".slew_per_s = {f32(a['slew_per_s'])}",
               f".antiwindup = {aw}", f".u_safe = {f32(p['u_safe'])}",
               ".switching_mode = " + ("CTL_SWITCHING_PAPER"
                                       if p.get("switching_mode", "discrete") == "paper"
                                       else "CTL_SWITCHING_DISCRETE"),
               f".safe_hold_periods = {int(a.get('safe_hold_periods', 0))}U",
               f".safe_jump = {'true' if a.get('safe_jump', False) else 'false'}",
               f".f = {net_init(p['f'], p['order'])}", f".g = {net_init(p['g'], p['order'])}"]
    return fields


def ctl_params_init(name: str, p: dict[str, Any]) -> str:
    """`const ctl_params_t NAME = {...};`"""
    return f"const ctl_params_t {name} = {{\n    " + ",\n    ".join(ctl_params_fields(p)) + "\n};\n"


def app_config_init(name: str, p: dict[str, Any], secret: bytes | None = None) -> str:
    """`const app_config_t NAME = {...};` with the "reference" and "app" sections, defaulting
    as the Linux loader (config/params_json.c) does: no reference = y_d 0, 5 stale periods,
    telemetry every 10 ticks."""
    ref = p.get("reference", {})
    amp = list(ref.get("amplitude", []))
    n = len(amp)
    if n > 4:
        raise ValueError(f"reference: {n} sines, the firmware takes at most 4")
    app = p.get("app", {})
    ctl = ",\n        ".join(ctl_params_fields(p))
    return (f"const app_config_t {name} = {{\n"
            f"    .ctl = {{\n        {ctl}\n    }},\n"
            f"    .ref = {{.n_sines = {n}U, .amplitude = {arr(amp, 4)}, "
            f".omega_rad_s = {arr(list(ref.get('omega_rad_s', [])), 4)}, "
            f".phase_rad = {arr(list(ref.get('phase_rad', [])), 4)}, "
            f".offset = {f32(ref.get('offset', 0.0))}}},\n"
            f"    .stale_periods = {int(app.get('stale_periods', 5))}U,\n"
            f"    .telemetry_divider = {int(app.get('telemetry_divider', 10))}U,\n"
            f"    .xcp = {xcp_init(secret)},\n}};\n")


def xcp_init(secret: bytes | None) -> str:
    """The XCP slave of the image: on, the default identifiers, 1 Mbit/s, DAQ up to 90 % of
    the bus, 10 s of lock-out after a wrong key, the HAL's clock (hal_time_us) and random
    source (hal_random), the image's build identity (rbfctl_epk, in main.c). Without a
    secret (16 bytes), calibration and DAQ stay locked; measurement reads work."""
    if secret is not None and len(secret) != 16:
        raise ValueError(f"XCP secret: {len(secret)} bytes, expected 16")
    key = ", ".join(f"0x{b:02x}U" for b in (secret or bytes(16)))
    return ("{.enabled = true, .id_cmd = APP_XCP_ID_CMD, .id_res = APP_XCP_ID_RES, "
            f".secret_set = {'true' if secret else 'false'}, .secret = {{{key}}}, "
            ".bitrate = 1000000U, .max_load_pct = 90U, .lockout_ms = 10000U, "
            ".clock_us = hal_time_us, .random = hal_random, .epk = rbfctl_epk}")
