"""Schema of a plant file (TOML): a phase-variable SISO plant of order 1..4, see
host_sim/plants/msd.toml and docs/your-plant.md."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import pydantic
from pydantic import Field, create_model, model_validator

from .common import Range, Reference, Strict, describe

MAX_PARAMETERS = 16  # a plant a person describes; design refits at 2**16 corners at most

NAME = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]


class State(Strict):
    """One state x_i: its name, unit and operating range (the RBF domain)."""

    name: str
    unit: str = ""
    region: Range


class Input(Strict):
    """The input u: its name, unit and the actuator's range and slew rate (what host_sim
    design limits the command to where [design] does not say u_min, u_max, slew_per_s)."""

    name: str = "u"
    unit: str = ""
    range: Range | None = None                          # [u_min, u_max], u_max > 0
    slew_per_s: Annotated[float, Field(gt=0)] | None = None

    @model_validator(mode="after")
    def _range(self) -> Input:
        if self.range is not None and not self.range[1] > 0:
            raise ValueError(f"range {list(self.range)}: u_max must be > 0 (an actuator "
                             "that only pushes the other way is written with its own sign: "
                             "u in [0, u_max], and g as the physics has it)")
        return self


class Parameter(Strict):
    """A named physical parameter: nominal value and a-priori range (A4 boxes come from it)."""

    nominal: float
    range: Range
    unit: str = ""
    note: str = ""

    @model_validator(mode="after")
    def _nominal_in_range(self) -> Parameter:
        if not self.range[0] <= self.nominal <= self.range[1]:
            raise ValueError(f"nominal {self.nominal} is outside range {self.range}")
        return self


class Dynamics(Strict):
    """x_n' = f(x, p) + g(x, p) u + d, as expressions in x1..xn and the parameters."""

    f: str
    g: str


class Target(Strict):
    """The tracking target a design of this plant is held to."""

    text: str
    rms_e_max: Annotated[float, Field(gt=0)]


class Design(Strict):
    """[design]: the choices `host_sim design` makes a controller from (defaults in brackets)."""

    train_at: dict[str, float] = {}   # parameter values the network is fitted to [nominal]
    grid: list[Annotated[int, Field(ge=1)]] | None = None  # neurons per state [by order]
    width_factor: Annotated[float, Field(gt=0)] = 1.5
    samples: Annotated[int, Field(ge=2)] | None = None    # training samples per state
    ridge: Annotated[float, Field(ge=0)] = 1e-6
    box_margin: Annotated[float, Field(ge=0)] = 0.1
    delta_fraction: Annotated[float, Field(gt=0)] = 0.1
    range_draws: Annotated[int, Field(ge=0)] = 64      # random parameter draws beside corners
    ts_s: Annotated[float, Field(gt=0)] = 0.001
    lambda_: Annotated[float, Field(ge=0, alias="lambda")] = 10.0
    k_s: Annotated[float, Field(gt=0)] = 20.0
    phi: Annotated[float, Field(gt=0)] = 0.01
    s_lim: Annotated[float, Field(gt=0)] = 0.1
    g_m: Annotated[float, Field(gt=0)] | None = None   # [half the smallest g]
    d: Annotated[float, Field(ge=0)] = 0.01
    d_f: Annotated[float, Field(ge=0)] = 0.01
    d_g: Annotated[float, Field(ge=0)] = 1e-4
    gamma_f: Annotated[float, Field(gt=0)] = 2000.0
    gamma_g: Annotated[float, Field(gt=0)] = 2000.0
    u_min: float | None = None                         # the actuator's lower limit [-u_max]
    u_max: Annotated[float, Field(gt=0)] | None = None  # [input.range]
    slew_per_s: Annotated[float, Field(gt=0)] | None = None  # [input.slew_per_s, rules]
    switching_mode: Literal["discrete", "paper"] = "discrete"
    duration_s: Annotated[float, Field(gt=0)] = 10.0
    transient_s: Annotated[float, Field(ge=0)] = 2.0
    reference: Reference | None = None  # y_d = offset + sum A_j sin(w_j t + p_j) [rules]


class PlantFile(Strict):
    """A whole plant file: expressions ([dynamics]) or a Python class (python = "mod:Class")."""

    name: NAME
    description: str = ""
    source: str
    order: Annotated[int, Field(ge=1, le=4)]
    input: Input = Input()
    states: list[State]
    parameters: Annotated[dict[NAME, Parameter], Field(max_length=MAX_PARAMETERS)] = {}
    dynamics: Dynamics | None = None
    python: Annotated[str, Field(pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")] | None = None
    target: Target
    design: Design | None = None

    @model_validator(mode="after")
    def _consistent(self) -> PlantFile:
        if len(self.states) != self.order:
            raise ValueError(f"states: order {self.order} needs {self.order} states, "
                             f"got {len(self.states)}")
        if (self.dynamics is None) == (self.python is None):
            raise ValueError("give exactly one of [dynamics] (expressions) and python = "
                             "\"module:Class\"")
        clash = {f"x{i + 1}" for i in range(self.order)} & set(self.parameters)
        if clash:
            raise ValueError(f"parameters: {sorted(clash)} are state names")
        return self


def _named(data: Any) -> type[Strict]:
    """PlantFile with a field per parameter the data names (aliases, so any name fits), for
    the error messages only (its fields', without PlantFile's checks across them):
    common.describe spells a key of a model's field, not a key of a dict, so
    'parameters.m.nominal' needs m to be a field."""
    params = data.get("parameters") if isinstance(data, dict) else None
    if not isinstance(params, dict) or not params or len(params) > MAX_PARAMETERS or \
            not all(isinstance(k, str) for k in params):
        return PlantFile
    fields: dict[str, Any] = {f"p{i}": (Parameter, Field(alias=k)) for i, k in
                              enumerate(params)}
    table = create_model("Parameters", __base__=Strict, **fields)
    others: dict[str, Any] = {k: (f.annotation, f) for k, f in PlantFile.model_fields.items()
                              if k != "parameters"}
    return create_model("PlantFile", __base__=Strict, parameters=(table, ...), **others)


def validate(data: Any, path: Path | str) -> PlantFile:
    """data as a PlantFile, or one ValueError whose lines name the file, the table and the
    key, a parameter by its name (parameters.m.nominal)."""
    try:
        return PlantFile.model_validate(data)
    except pydantic.ValidationError as exc:
        first = exc
    named = _named(data)
    if named is not PlantFile:
        try:
            named.model_validate(data)
        except pydantic.ValidationError as exc:
            raise ValueError(describe(exc, named, path)) from None
    raise ValueError(describe(first, PlantFile, path))
