"""Schema of PARAMS.json ("rbfctl-params/1"), the controller file, and its strict JSON reader.

The C loader (config/params_json.c with json_strict.c) and this module accept the same
texts: tests/py/test_params_corpus.py runs one corpus of good and bad files through both.
The rules, on both sides:
- RFC 8259 JSON only: no byte-order mark, no NUL, UTF-8, no NaN/Infinity, no 010 or 1.;
  no key twice in one object; no \\u0000 and no lone surrogate in a string;
- every table's keys are known (comment and meta are free-form);
- numbers are finite and representable in single precision (|v| <= FLT_MAX);
- array sizes follow the network: H centres of n values, H widths, H + 1 estimates.
What ctl_validate() checks beyond this (boxes, signs, derived quantities) is left to the
firmware's own code: host_sim.sil.params.load() asks it through the SIL library.
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, model_validator

from .common import Reference, Strict

FLT_MAX = 3.4028234663852886e38
# What a scenario's case may change in the controller file (host_sim.sil.params.with_overrides)
OVERRIDABLE = ("adapt", "switching", "switching_mode", "k_s", "lambda", "phi", "s_lim", "g_m",
               "d", "d_f", "d_g", "ts_s", "u_safe", "actuator.u_min", "actuator.u_max",
               "actuator.slew_per_s", "actuator.antiwindup")
FORMAT = "rbfctl-params/1"
MAX_ORDER = 4
MAX_NEURONS = 16


def _f32(v: float) -> float:
    if not (math.isfinite(v) and abs(v) <= FLT_MAX):
        raise ValueError(f"{v} is not a finite single-precision number")
    return v


def _whole(lo: int, hi: int) -> Callable[[float], int]:
    def check(v: float) -> int:
        if not (v == math.floor(v) and lo <= v <= hi):
            raise ValueError(f"expected a whole number from {lo} to {hi}")
        return int(v)
    return check


def _sign(v: float) -> float:
    if v not in (1.0, -1.0):
        raise ValueError("expected 1 or -1 (the sign of g over the region)")
    return v


F32 = Annotated[float, AfterValidator(_f32)]
Vector = list[F32]


class Actuator(Strict):
    """"actuator"."""

    input_sign: Annotated[float, AfterValidator(_sign)] = 1.0  # u = input_sign * the law's v
    u_min: F32 | None = None  # the lower limit, < u_max [-u_max: the symmetric range]
    u_max: F32
    slew_per_s: F32
    antiwindup: Literal["freeze", "uc", "none"] = "freeze"
    safe_hold_periods: Annotated[float, AfterValidator(_whole(0, 65535))] = 0
    safe_jump: bool = False
    comment: Any = None


class Network(Strict):
    """"f" or "g": H centres, H widths (a number: the same on every axis), H + 1 estimates."""

    centres: Annotated[list[Vector], Field(max_length=MAX_NEURONS)]
    sigma: list[F32 | Vector]
    theta0: Vector
    lower: Vector
    upper: Vector
    gamma: F32 | Vector
    delta: F32
    comment: Any = None

    def check_sizes(self, name: str, order: int) -> None:
        """Array sizes against the network's H and the plant order (ValueError naming them)."""
        h = len(self.centres)
        for i, c in enumerate(self.centres):
            if len(c) != order:
                raise ValueError(f"{name}.centres[{i}]: expected {order} numbers (one per state)")
        if len(self.sigma) != h:
            raise ValueError(f"{name}.sigma: expected {h} widths (one per centre)")
        for i, s in enumerate(self.sigma):
            if isinstance(s, list) and len(s) != order:
                raise ValueError(f"{name}.sigma[{i}]: expected {order} numbers (one per state)")
        for key in ("theta0", "lower", "upper", "gamma"):
            v = getattr(self, key)
            if isinstance(v, list) and len(v) != h + 1:
                raise ValueError(f"{name}.{key}: expected {h + 1} numbers")


class App(Strict):
    """"app": the firmware application's settings."""

    stale_periods: Annotated[float, AfterValidator(_whole(1, 65535))] = 5
    telemetry_divider: Annotated[float, AfterValidator(_whole(1, 65535))] = 10
    comment: Any = None


class ParamsReference(Reference):
    """"reference", with single-precision values."""

    amplitude: Annotated[list[F32], Field(max_length=4)]
    omega_rad_s: Annotated[list[F32], Field(max_length=4)]
    phase_rad: Annotated[list[F32], Field(max_length=4)]
    offset: F32 = 0.0


class ParamsFile(Strict):
    """A whole PARAMS.json."""

    format: Literal["rbfctl-params/1"]
    order: Annotated[float, AfterValidator(_whole(1, MAX_ORDER))]
    ts_s: F32
    lambda_: F32 = Field(alias="lambda")
    k_s: F32
    phi: F32
    s_lim: F32
    g_m: F32
    d: F32
    d_f: F32
    d_g: F32
    adapt: bool
    switching: bool
    switching_mode: Literal["discrete", "paper"] = "discrete"
    u_safe: F32
    actuator: Actuator
    f: Network
    g: Network
    reference: ParamsReference
    app: App = App()
    comment: Any = None
    meta: Any = None

    @model_validator(mode="after")
    def _sizes(self) -> ParamsFile:
        self.f.check_sizes("f", int(self.order))
        self.g.check_sizes("g", int(self.order))
        return self


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    seen: dict[str, Any] = {}
    for key, value in pairs:
        if key in seen:
            raise ValueError(f"duplicate key '{key}' (each key may appear once)")
        seen[key] = value
    return seen


def _no_constants(name: str) -> float:
    raise ValueError(f"'{name}' is not JSON (a number must be finite)")


def _check_strings(node: Any) -> None:
    """No NUL and no lone surrogate in any key or string (the C side cannot hold them)."""
    texts: list[str] = []
    if isinstance(node, dict):
        texts.extend(node)
        for v in node.values():
            _check_strings(v)
    elif isinstance(node, list):
        for v in node:
            _check_strings(v)
    elif isinstance(node, str):
        texts.append(node)
    for t in texts:
        if "\x00" in t:
            raise ValueError(f"\\u0000 in the string {t!r}")
        try:
            t.encode("utf-8")
        except UnicodeEncodeError:
            raise ValueError(f"lone UTF-16 surrogate in the string {t!r}") from None


MAX_DEPTH = 64  # as JSON_STRICT_MAX_DEPTH in config/json_strict.h


def _depth(node: Any) -> int:
    """Nesting depth of arrays and objects (a scalar is 0)."""
    if isinstance(node, dict):
        return 1 + max((_depth(v) for v in node.values()), default=0)
    if isinstance(node, list):
        return 1 + max((_depth(v) for v in node), default=0)
    return 0


def parse_json(data: bytes) -> Any:
    """Strict RFC 8259 parsing of a whole file's bytes (ValueError saying what is wrong)."""
    if data.startswith(b"\xef\xbb\xbf"):
        raise ValueError("the file starts with a UTF-8 byte-order mark; save it as UTF-8 "
                         "without one")
    if b"\x00" in data:
        raise ValueError("NUL byte (is this a text file?)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"not valid UTF-8 at byte {exc.start}") from None
    try:
        tree = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constants)
        deep = _depth(tree) > MAX_DEPTH
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON: {exc}") from None
    except RecursionError:
        deep = True
    if deep:
        raise ValueError(f"nested deeper than {MAX_DEPTH} arrays and objects")
    _check_strings(tree)
    return tree
