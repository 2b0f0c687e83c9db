"""Scenario files (TOML): plant, reference, disturbance, controller file and the cases to run.

See host_sim/scenarios/paper.toml for the annotated example. A case names a variant of the
run: parameter overrides (adapt, switching, ...) and extra disturbance pulses.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import params as params_mod

KNOWN_TOP = {"name", "description", "duration_s", "substeps", "params", "transient_s",
             "plant", "reference", "disturbance", "cases"}
KNOWN_CASE = {"name", "title", "overrides", "pulses", "adapt", "switching"}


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
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such scenario file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    unknown = set(data) - KNOWN_TOP
    if unknown:
        raise ValueError(f"{path}: unknown top-level field(s) {sorted(unknown)}")
    for key in ("duration_s", "params", "plant", "reference"):
        if key not in data:
            raise ValueError(f"{path}: missing field '{key}'")
    duration = float(data["duration_s"])
    substeps = int(data.get("substeps", 4))
    if not duration > 0:
        raise ValueError(f"{path}: duration_s must be > 0, got {duration}")
    if substeps < 1:
        raise ValueError(f"{path}: substeps must be >= 1, got {substeps}")
    cases = []
    for i, c in enumerate(data.get("cases", [{"name": "default"}])):
        unknown = set(c) - KNOWN_CASE
        if unknown:
            raise ValueError(f"{path}: cases[{i}]: unknown field(s) {sorted(unknown)}")
        if "name" not in c:
            raise ValueError(f"{path}: cases[{i}]: missing field 'name'")
        overrides = dict(c.get("overrides", {}))
        for key in ("adapt", "switching"):
            if key in c:
                overrides[key] = bool(c[key])
        cases.append(Case(name=str(c["name"]), title=str(c.get("title", c["name"])),
                          overrides=overrides, pulses=list(c.get("pulses", []))))
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: case names must be unique, got {names}")
    params_path = (path.parent / str(data["params"])).resolve()
    return Scenario(path=path, name=str(data.get("name", path.stem)),
                    description=str(data.get("description", "")), duration_s=duration,
                    substeps=substeps, transient_s=float(data.get("transient_s", 0.0)),
                    params_path=params_path, plant=dict(data["plant"]),
                    reference=dict(data["reference"]),
                    disturbance=dict(data.get("disturbance", {})), cases=cases)
