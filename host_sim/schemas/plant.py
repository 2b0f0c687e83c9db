"""Schema of a plant file (TOML): a phase-variable SISO plant of order 1..4, see
host_sim/plants/msd.toml and README ("Your own plant")."""
from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from .common import Range, Strict

NAME = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]


class State(Strict):
    """One state x_i: its name, unit and operating range (the RBF domain)."""

    name: str
    unit: str = ""
    region: Range


class Input(Strict):
    """The input u: its name and unit."""

    name: str = "u"
    unit: str = ""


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


class PlantFile(Strict):
    """A whole plant file: expressions ([dynamics]) or a Python class (python = "mod:Class")."""

    name: NAME
    description: str = ""
    source: str
    order: Annotated[int, Field(ge=1, le=4)]
    input: Input = Input()
    states: list[State]
    parameters: dict[NAME, Parameter] = {}
    dynamics: Dynamics | None = None
    python: Annotated[str, Field(pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")] | None = None
    target: Target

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
