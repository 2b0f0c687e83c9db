"""PARAMS.json: the controller configuration shared by the firmware tools and host_sim.

The format ("rbfctl-params/1") is documented in docs/params-json.md; the C loader
(config/params_json.c) is the authority on what is accepted. This module reads and writes
the file and applies per-case overrides (adapt, switching, ...).
"""
from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

from host_sim.schemas import common as schema
from host_sim.schemas import params as params_schema
from host_sim.support import files
from host_sim.support.atomic import write_text_atomic

FORMAT = params_schema.FORMAT
OVERRIDABLE = params_schema.OVERRIDABLE


def read_bytes(path: str | Path, what: str = "parameter file") -> bytes:
    """A PARAMS.json's bytes: a regular file of at most PARAMS_LIMIT bytes, with errors that
    say what the path is instead (ValueError; host_sim.support.files.read_bytes)."""
    return files.read_bytes(path, what, files.PARAMS_LIMIT)


def parse(data: bytes, source: str | Path, firmware_check: bool = True) -> dict[str, Any]:
    """Check PARAMS.json bytes: strict JSON, the schema, then (firmware_check) the firmware's
    own loader and ctl_validate() through the SIL library. ValueError names source and the
    field; the result is the parsed tree."""
    try:
        tree = params_schema.parse_json(data)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    if not isinstance(tree, dict) or tree.get("format") != FORMAT:
        raise ValueError(f"{source}: not a {FORMAT} parameter file (field 'format')")
    schema.validate(params_schema.ParamsFile, tree, source)
    if firmware_check:
        from host_sim.sil.native import firmware_verdict
        verdict = firmware_verdict(data)
        if verdict is not None:
            raise ValueError(f"{source}: {verdict}")
    return tree


def load(path: str | Path, firmware_check: bool = True) -> dict[str, Any]:
    """Read and check a PARAMS.json file (see parse()); ValueError names the path."""
    path = Path(path)
    return parse(read_bytes(path), path, firmware_check)


def save(params: dict[str, Any], path: str | Path) -> None:
    """Write a PARAMS.json file atomically (stable key order, one value per line where short)."""
    write_text_atomic(Path(path), json.dumps(params, indent=1, allow_nan=False) + "\n")


def with_overrides(params: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of params with top-level fields and actuator.* fields replaced."""
    out = copy.deepcopy(params)
    for key, value in overrides.items():
        if key not in OVERRIDABLE:
            raise ValueError(f"override {key!r}: not a parameter that a case may change "
                             f"(one of {', '.join(OVERRIDABLE)})")
        if key.startswith("actuator."):
            out["actuator"][key[9:]] = value
        else:
            out[key] = value
    return out


def actuator_range(params: dict[str, Any]) -> tuple[float, float]:
    """(u_min, u_max) of a PARAMS.json: actuator.u_min, or -u_max when it is absent."""
    act = params["actuator"]
    u_max = float(act["u_max"])
    return (float(act["u_min"]) if act.get("u_min") is not None else -u_max), u_max


def bound_sum(net: dict[str, Any]) -> float:
    """sum_i max(|a_i|, |b_i|) of one network's box, as in (19)."""
    return float(sum(max(abs(a), abs(b)) for a, b in zip(net["lower"], net["upper"])))
