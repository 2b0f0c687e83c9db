"""Schema of scenario files (TOML), see host_sim/scenarios/paper.toml."""
from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, ValidationInfo, field_validator, model_validator

from .common import Reference, Strict, closest_key
from .params import FLT_MAX, OVERRIDABLE

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]

# What one run can do: its control periods, the plant's RK4 sub-steps in each, and the
# periods the firmware accepts (ctl_validate(): CTL_TS_MIN_S, CTL_TS_MAX_S). A run of
# MAX_STEPS periods keeps its log of about 30 numbers a period, some 2 GB.
MAX_STEPS = 10_000_000
MAX_SUBSTEPS = 1000
TS_MIN_S, TS_MAX_S = 1e-6, 3600.0
MAX_DURATION_S = MAX_STEPS * TS_MAX_S          # no period makes a longer run short enough
OMEGA_MAX = math.pi / TS_MIN_S                 # Nyquist of the shortest period
DIST_OMEGA_MAX = math.pi * MAX_SUBSTEPS / TS_MIN_S  # ... of the finest plant integration


def _duration(v: float) -> float:
    if v > MAX_DURATION_S:
        raise ValueError(f"more than any run can last: at most {MAX_DURATION_S:g} s "
                         f"({MAX_STEPS} steps of the longest period the firmware accepts, "
                         f"{TS_MAX_S:g} s)")
    return v


def _substeps(v: int) -> int:
    if v > MAX_SUBSTEPS:
        raise ValueError(f"at most {MAX_SUBSTEPS} RK4 sub-steps per control period")
    return v


def _f32(v: float) -> float:
    if abs(v) > FLT_MAX:
        raise ValueError(f"beyond single precision, which the firmware's reference is "
                         f"(|value| at most {FLT_MAX:.6g})")
    return v


def _omega(limit: float, what: str) -> Callable[[float], float]:
    def check(v: float) -> float:
        if abs(v) > limit:
            raise ValueError(f"above the Nyquist frequency of {what} ({limit:.6g} rad/s)")
        return v
    return check


def _noise(v: float) -> float:
    if v > FLT_MAX:
        raise ValueError(f"at most {FLT_MAX:.6g}: beyond single precision, which the "
                         "controller sees the state in (and beyond what a uniform draw spans)")
    return v + 0.0  # -0.0 as 0.0: numpy's uniform(-w, w) refuses high < low by sign


Duration = Annotated[float, Field(gt=0), AfterValidator(_duration)]
Noise = Annotated[float, Field(ge=0), AfterValidator(_noise)]  # +- a uniform draw
Substeps = Annotated[int, Field(ge=1), AfterValidator(_substeps)]
F32 = Annotated[float, AfterValidator(_f32)]
Omega = Annotated[float, AfterValidator(_omega(
    OMEGA_MAX, f"the shortest control period the firmware accepts, pi / {TS_MIN_S:g} s"))]
DisturbanceOmega = Annotated[float, AfterValidator(_omega(
    DIST_OMEGA_MAX, f"the finest plant integration, pi * {MAX_SUBSTEPS} sub-steps / "
                    f"{TS_MIN_S:g} s"))]


def _path(v: str) -> str:
    if "\x00" in v:
        raise ValueError("a path cannot hold a NUL character")
    return v


# a file's name, relative or absolute (at most PATH_MAX / 4: a message names it in full)
PathText = Annotated[str, Field(max_length=1024), AfterValidator(_path)]
_STEM = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+ -]{0,99}")


def _stem(v: str) -> str:
    if not _STEM.fullmatch(v):
        raise ValueError("names files of the output: 1 to 100 letters, digits, spaces and "
                         "_ . + -, not starting with . - or a space (no folder, so nothing is "
                         "written outside the output folder)")
    return v


# What names a file of the output (a case's <name>.csv, a campaign's out/campaign/<name>)
FileStem = Annotated[str, AfterValidator(_stem)]


def before_the_end(transient: float, duration: float | None) -> None:
    """transient_s must leave a part of the run after it (ValueError otherwise)."""
    if duration is not None and not transient < duration:
        raise ValueError(f"must be less than duration_s = {duration:g} s: the metrics after "
                         "the transient need a part of the run after it")


class MsdPlant(Strict):
    """[plant] model = "msd": m x'' + b x'|x'| + k0 x + k1 x^3 = k u, (33)."""

    model: Literal["msd"]
    m: Positive
    b: float
    k0: float
    k1: float
    k: float = 1.0
    x0: list[float] | None = None


class LinearPlant(Strict):
    """[plant] model = "linear": x^(n) = -a^T x + b u, a chain of order len(a)."""

    model: Literal["linear"]
    a: Annotated[list[float], Field(min_length=1, max_length=4)]
    b: float
    x0: list[float] | None = None


class FilePlant(Strict):
    """[plant] model = "file": a plant file (path relative to the scenario, or a library name)
    with the true values of some of its parameters (the others: their nominal values)."""

    model: Literal["file"]
    file: PathText
    parameters: dict[str, float] = {}
    x0: list[float] | None = None


class Pulse(Strict):
    """A disturbance pulse: amplitude from start_s to end_s, with linear ramps of rise_s."""

    start_s: NonNegative
    end_s: NonNegative
    amplitude: float
    rise_s: NonNegative = 0.0

    @field_validator("end_s")
    @classmethod
    def _after_the_start(cls, v: float, info: ValidationInfo) -> float:
        start = info.data.get("start_s")
        if start is not None and v < start:
            raise ValueError(f"end_s = {v} is before start_s = {start}")
        if start is not None and v == start:
            raise ValueError(f"end_s = {v} is the same as start_s: the pulse has no length")
        return v

    @field_validator("rise_s")
    @classmethod
    def _ramps_fit(cls, v: float, info: ValidationInfo) -> float:
        start, end = info.data.get("start_s"), info.data.get("end_s")
        if start is not None and end is not None and 2.0 * v > end - start:
            raise ValueError(f"the two ramps must fit in the pulse: at most (end_s - "
                             f"start_s) / 2 = {0.5 * (end - start):g} s")
        return v


class ScenarioReference(Reference):
    """[reference], as the firmware's reference takes it: single-precision values, and
    frequencies that some control period the firmware accepts can sample."""

    amplitude: Annotated[list[F32], Field(max_length=4)]
    omega_rad_s: Annotated[list[Omega], Field(max_length=4)]
    phase_rad: Annotated[list[F32], Field(max_length=4)]
    offset: F32 = 0.0


class Disturbance(Strict):
    """[disturbance]: bias + sines + uniform noise + pulses."""

    bias: float = 0.0
    sine_amplitude: list[float] = []
    sine_omega_rad_s: list[DisturbanceOmega] = []
    sine_phase_rad: list[float] = []
    noise: Noise = 0.0
    seed: Annotated[int, Field(ge=0)] = 0  # numpy's generators take no negative seed
    pulses: list[Pulse] = []
    measurement_noise: list[Noise] = []  # +- on each state the controller sees

    @model_validator(mode="after")
    def _same_lengths(self) -> Disturbance:
        n = {len(self.sine_amplitude), len(self.sine_omega_rad_s), len(self.sine_phase_rad)}
        if len(n) != 1:
            raise ValueError("sine_amplitude, sine_omega_rad_s and sine_phase_rad need one "
                             "value per sine each")
        return self


class Case(Strict):
    """[[cases]]: one run of the scenario."""

    name: FileStem  # the run's files are <name>.csv, ... in the output folder
    title: str | None = None
    overrides: dict[str, Any] = {}
    pulses: list[Pulse] = []
    adapt: bool | None = None
    switching: bool | None = None

    @model_validator(mode="after")
    def _known_overrides(self) -> Case:
        for key in self.overrides:
            if key not in OVERRIDABLE:
                close = closest_key(key, list(OVERRIDABLE))
                hint = f"; did you mean '{close}'?" if close else ""
                raise ValueError(f"overrides: unknown key '{key}'{hint} (a case may change "
                                 f"{', '.join(OVERRIDABLE)})")
        return self


class ScenarioFile(Strict):
    """A whole scenario file."""

    name: str | None = None
    description: str = ""
    duration_s: Duration
    substeps: Substeps = 4
    transient_s: NonNegative = 0.0
    params: PathText
    plant: Annotated[MsdPlant | LinearPlant | FilePlant, Field(discriminator="model")]
    reference: ScenarioReference
    disturbance: Disturbance = Disturbance()
    cases: Annotated[list[Case], Field(min_length=1)] = [Case(name="default")]

    @field_validator("transient_s")
    @classmethod
    def _transient_before_the_end(cls, v: float, info: ValidationInfo) -> float:
        before_the_end(v, info.data.get("duration_s"))
        return v

    @model_validator(mode="after")
    def _unique_cases(self) -> ScenarioFile:
        names = [c.name for c in self.cases]
        if len(set(names)) != len(names):
            twice = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"case names must be unique: {', '.join(twice)} more than once")
        return self
