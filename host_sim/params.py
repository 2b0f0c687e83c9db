"""PARAMS.json: the controller configuration shared by the firmware tools and host_sim.

The format ("rbfctl-params/1") is documented in README.md; the C loader
(tools/c/params_json.c) is the authority on what is accepted. This module reads and writes
the file and applies per-case overrides (adapt, switching, ...).
"""
from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

FORMAT = "rbfctl-params/1"
OVERRIDABLE = ("adapt", "switching", "k_s", "lambda", "phi", "s_lim", "g_m", "d", "d_f", "d_g",
               "ts_s", "u_safe")


def load(path: str | Path) -> dict[str, Any]:
    """Read a PARAMS.json file; raises ValueError with the path on a bad file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such parameter file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} parameter file (field 'format')")
    return data


def save(params: dict[str, Any], path: str | Path) -> None:
    """Write a PARAMS.json file (stable key order, one value per line where short)."""
    Path(path).write_text(json.dumps(params, indent=1) + "\n", encoding="utf-8")


def with_overrides(params: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of params with top-level fields and actuator.* fields replaced."""
    out = copy.deepcopy(params)
    for key, value in overrides.items():
        if key in OVERRIDABLE:
            out[key] = value
        elif key.startswith("actuator.") and key[9:] in ("u_max", "slew_per_s", "antiwindup"):
            out["actuator"][key[9:]] = value
        else:
            raise ValueError(f"override {key!r}: not a parameter that a case may change "
                             f"(one of {', '.join(OVERRIDABLE)}, actuator.u_max, "
                             "actuator.slew_per_s, actuator.antiwindup)")
    return out


def bound_sum(net: dict[str, Any]) -> float:
    """sum_i max(|a_i|, |b_i|) of one network's box, as in (19)."""
    return float(sum(max(abs(a), abs(b)) for a, b in zip(net["lower"], net["upper"])))
