"""Scenario files (TOML): plant, reference, disturbance, controller file and the cases to run.

See host_sim/scenarios/paper.toml for the annotated example. A case names a variant of the
run: parameter overrides (adapt, switching, ...) and extra disturbance pulses.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from host_sim.schemas import common as schema
from host_sim.schemas import scenario as scenario_schema
from host_sim.sil import params as params_mod


@dataclass
class Case:
    """One run of a scenario."""

    name: str
    title: str
    overrides: dict[str, Any] = field(default_factory=dict)
    pulses: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class Scenario:
    """A parsed scenario file."""

    path: Path
    name: str
    description: str
    duration_s: float
    substeps: int
    transient_s: float
    params_path: Path
    plant: dict[str, Any]
    reference: dict[str, Any]
    disturbance: dict[str, Any]
    cases: list[Case]

    def params(self) -> dict[str, Any]:
        """The controller parameters the scenario names."""
        return params_mod.load(self.params_path)

    def region(self) -> list[tuple[str, float, float]] | None:
        """The plant's operating region, a (name, low, high) per state, from its plant file
        (None for the built-in models, which have none)."""
        if self.plant.get("model") != "file":
            return None
        from host_sim.plant.plantfile import find  # sympy: loaded only for a plant file
        return [(st.name, float(st.region[0]), float(st.region[1]))
                for st in find(str(self.plant["file"])).spec.states]

    def case(self, name: str) -> Case:
        """The case called name (ValueError listing the names otherwise)."""
        for c in self.cases:
            if c.name == name:
                return c
        raise ValueError(f"{self.path}: no case {name!r}; cases are "
                         f"{', '.join(c.name for c in self.cases)}")


def load(path: str | Path) -> Scenario:
    """Read and check a scenario file; ValueError names the file and the field."""
    path = Path(path)
    try:
        data = tomllib.loads(params_mod.read_bytes(path, "scenario file").decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    sc = schema.validate(scenario_schema.ScenarioFile, data, path)
    cases = []
    for c in sc.cases:
        overrides = dict(c.overrides)
        for key in ("adapt", "switching"):
            value = getattr(c, key)
            if value is not None:
                overrides[key] = value
        cases.append(Case(name=c.name, title=c.title or c.name, overrides=overrides,
                          pulses=[p.model_dump() for p in c.pulses]))
    params_path = (path.parent / sc.params).resolve()
    plant = sc.plant.model_dump(exclude_none=True)
    if plant["model"] == "file":  # a path relative to the scenario, or a library plant's name
        rel = path.parent / plant["file"]
        plant["file"] = str(rel.resolve()) if rel.exists() else plant["file"]
    return Scenario(path=path, name=sc.name or path.stem, description=sc.description,
                    duration_s=sc.duration_s, substeps=sc.substeps, transient_s=sc.transient_s,
                    params_path=params_path, plant=plant,
                    reference=sc.reference.model_dump(exclude={"comment"}),
                    disturbance=sc.disturbance.model_dump(), cases=cases)
