"""Schema of the training file (TOML), see host_sim/scenarios/paper_train.toml."""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from .common import Range, Strict
from .params import MAX_NEURONS
from .scenario import TS_MAX_S, TS_MIN_S, ScenarioReference

MAX_SAMPLES = 250_000  # training samples on the grid over the domain (500 x 500)

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
PositiveInt = Annotated[int, Field(ge=1)]


class InitialModel(Strict):
    """[model]: the wrong initial model (34) the f network is trained on."""

    type: Literal["msd"] = "msd"
    m: Positive
    b: float
    k0: float
    k1: float
    k: float = 1.0


class Ranges(Strict):
    """[ranges]: a priori [low, high] of each physical parameter; the boxes come from these."""

    m: Range | None = None
    b: Range | None = None
    k0: Range | None = None
    k1: Range | None = None
    k: Range | None = None

    @model_validator(mode="after")
    def _positive_mass_and_gain(self) -> Ranges:
        for key in ("m", "k"):
            r = getattr(self, key)
            if r is not None and not r[0] > 0:
                raise ValueError(f"{key} must be > 0 over its range, got [{r[0]}, {r[1]}]")
        return self


class Network(Strict):
    """[network]: where the neurons go and how the fit and the boxes are made."""

    domain: Annotated[list[Range], Field(min_length=2, max_length=2)]
    centres: Literal["grid", "kmeans"] = "grid"
    grid: Annotated[list[PositiveInt], Field(min_length=2, max_length=2)] | None = None
    n_neurons: Annotated[int, Field(ge=1, le=16)] | None = None
    seed: int = 0
    width_factor: Positive = 1.0
    samples: Annotated[list[Annotated[int, Field(ge=2)]],
                       Field(min_length=2, max_length=2)] = [41, 41]
    ridge: NonNegative = 1e-9
    box_margin: NonNegative = 0.1
    delta_fraction: Positive = 0.1

    @field_validator("grid")
    @classmethod
    def _neurons_the_firmware_holds(cls, v: list[int] | None) -> list[int] | None:
        if v is not None and math.prod(v) > MAX_NEURONS:
            raise ValueError(f"{' x '.join(map(str, v))} = {math.prod(v)} neurons, more than "
                             f"the firmware's network holds ({MAX_NEURONS})")
        return v

    @field_validator("samples")
    @classmethod
    def _samples_a_fit_can_take(cls, v: list[int]) -> list[int]:
        if math.prod(v) > MAX_SAMPLES:
            raise ValueError(f"{' x '.join(map(str, v))} = {math.prod(v)} training samples, "
                             f"more than a fit takes ({MAX_SAMPLES})")
        return v

    @model_validator(mode="after")
    def _placement_needs_its_key(self) -> Network:
        if self.centres == "grid" and self.grid is None:
            raise ValueError("centres = \"grid\" needs grid = [n_x, n_v]")
        if self.centres == "kmeans" and self.n_neurons is None:
            raise ValueError("centres = \"kmeans\" needs n_neurons")
        for lo, hi in self.domain:
            if not hi > lo:
                raise ValueError(f"domain [{lo}, {hi}] is empty: give [low, high] with low < high")
        return self


class Actuator(Strict):
    """[controller.actuator]"""

    u_max: Positive
    slew_per_s: Positive
    antiwindup: Literal["freeze", "uc", "none"] = "freeze"
    safe_hold_periods: Annotated[int, Field(ge=0, le=65535)] = 0
    safe_jump: bool = False


class Controller(Strict):
    """[controller]: the paper's parameters and the choices it leaves open."""

    ts_s: Annotated[float, Field(ge=TS_MIN_S, le=TS_MAX_S)]  # what ctl_validate() accepts
    lambda_: float = Field(alias="lambda")
    k_s: float
    phi: float
    s_lim: float
    g_m: float
    d: float
    d_f: float
    d_g: float
    adapt: bool = True
    switching: bool = True
    switching_mode: Literal["discrete", "paper"] = "discrete"
    u_safe: float = 0.0
    gamma_f: Positive | list[Positive] = 1.0
    gamma_g: Positive | list[Positive] = 1.0
    actuator: Actuator


class TrainingFile(Strict):
    """A whole training file."""

    model: InitialModel
    ranges: Ranges = Ranges()
    network: Network
    controller: Controller
    reference: ScenarioReference


def as_dict(t: TrainingFile) -> dict[str, Any]:
    """The validated file as plain tables with every default filled in ("lambda" by name)."""
    return t.model_dump(by_alias=True, exclude_none=True)
