"""Schema of scenario files (TOML), see host_sim/scenarios/paper.toml."""
from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from .common import Reference, Strict, closest_key
from .params import OVERRIDABLE

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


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
    file: str
    parameters: dict[str, float] = {}
    x0: list[float] | None = None


class Pulse(Strict):
    """A disturbance pulse: amplitude from start_s to end_s, with linear ramps of rise_s."""

    start_s: NonNegative
    end_s: NonNegative
    amplitude: float
    rise_s: NonNegative = 0.0

    @model_validator(mode="after")
    def _ordered(self) -> Pulse:
        if self.end_s < self.start_s:
            raise ValueError(f"end_s = {self.end_s} is before start_s = {self.start_s}")
        return self


class Disturbance(Strict):
    """[disturbance]: bias + sines + uniform noise + pulses."""

    bias: float = 0.0
    sine_amplitude: list[float] = []
    sine_omega_rad_s: list[float] = []
    sine_phase_rad: list[float] = []
    noise: NonNegative = 0.0
    seed: int = 0
    pulses: list[Pulse] = []
    measurement_noise: list[NonNegative] = []  # +- on each state the controller sees

    @model_validator(mode="after")
    def _same_lengths(self) -> Disturbance:
        n = {len(self.sine_amplitude), len(self.sine_omega_rad_s), len(self.sine_phase_rad)}
        if len(n) != 1:
            raise ValueError("sine_amplitude, sine_omega_rad_s and sine_phase_rad need one "
                             "value per sine each")
        return self


class Case(Strict):
    """[[cases]]: one run of the scenario."""

    name: Annotated[str, Field(min_length=1)]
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
    duration_s: Positive
    substeps: Annotated[int, Field(ge=1)] = 4
    transient_s: NonNegative = 0.0
    params: str
    plant: Annotated[MsdPlant | LinearPlant | FilePlant, Field(discriminator="model")]
    reference: Reference
    disturbance: Disturbance = Disturbance()
    cases: Annotated[list[Case], Field(min_length=1)] = [Case(name="default")]

    @model_validator(mode="after")
    def _unique_cases(self) -> ScenarioFile:
        names = [c.name for c in self.cases]
        if len(set(names)) != len(names):
            raise ValueError(f"case names must be unique, got {names}")
        return self
