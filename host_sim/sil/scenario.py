"""Scenario files (TOML): plant, reference, disturbance, controller file and the cases to run.

See host_sim/scenarios/paper.toml for the annotated example. A case names a variant of the
run: parameter overrides (adapt, switching, ...) and extra disturbance pulses.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from host_sim.plant.from_scenario import check_parameter_names, plant_file_path
from host_sim.schemas import common as schema
from host_sim.schemas import scenario as scenario_schema
from host_sim.schemas.params import FLT_MAX
from host_sim.schemas.scenario import MAX_STEPS
from host_sim.sil import params as params_mod
from host_sim.support import files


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

    def params(self, check: bool = True) -> dict[str, Any]:
        """The controller parameters the scenario names, and (check) the scenario checked at
        their period (check_run); ValueError names the scenario, its key params and the
        problem."""
        try:
            p = params_mod.load(self.params_path)
        except ValueError as exc:
            raise ValueError("\n".join(f"{self.path}: params: {line}"
                                        for line in str(exc).splitlines())) from None
        if check:
            self.check_run(p)
        return p

    def check_run(self, params: dict[str, Any], duration_from: str | Path | None = None) -> None:
        """What each case would run with params (at its own ts_s where it overrides it): at
        least one and at most MAX_STEPS control periods, reference frequencies below the
        period's Nyquist frequency and their derivatives up to the plant's order in single
        precision, disturbance sines below the Nyquist frequency of the plant's RK4
        sub-steps. ValueError naming the file and the key; duration_s is reported against
        duration_from (a campaign that sets it) when given."""
        for i, case in enumerate(self.cases):
            ts = case.overrides.get("ts_s", params.get("ts_s"))
            if not isinstance(ts, (int, float)) or not 0 < ts < math.inf:
                continue  # the parameters' own check says what is wrong with it
            ts = float(ts)
            where = (f"{self.path}: cases[{i}].overrides.ts_s: duration_s = "
                     if "ts_s" in case.overrides else f"{duration_from or self.path}: "
                     "duration_s: ")
            steps = round(self.duration_s / ts)
            if steps > MAX_STEPS:
                raise ValueError(f"{where}{self.duration_s:g} s at ts_s = {ts:g} s is {steps} "
                                 f"steps, more than a run may have ({MAX_STEPS})")
            if steps < 1:
                raise ValueError(f"{where}{self.duration_s:g} s at ts_s = {ts:g} s is no "
                                 "step: a run needs at least one control period")
            self._check_signals(ts, int(params.get("order", 1)),
                                f" (ts_s = {ts:g} s of case {case.name})"
                                if "ts_s" in case.overrides else f" (ts_s = {ts:g} s)")

    def _check_signals(self, ts: float, order: int, period: str) -> None:
        """The reference and the disturbance sines against the period ts (check_run)."""
        ref = self.reference
        nyquist = math.pi / ts
        for j, (a, w) in enumerate(zip(ref.get("amplitude", []), ref.get("omega_rad_s", []))):
            if not abs(w) < nyquist:
                raise ValueError(f"{self.path}: reference.omega_rad_s[{j}]: {w:g} rad/s is not "
                                 "below the Nyquist frequency of the control period, pi / "
                                 f"ts_s = {nyquist:.6g} rad/s{period}")
            for k in range(1, order + 1):
                try:
                    size = abs(a) * abs(w) ** k
                except OverflowError:
                    size = math.inf
                if size > FLT_MAX:
                    raise ValueError(f"{self.path}: reference.amplitude[{j}]: {a:g} at "
                                     f"{w:g} rad/s makes the derivative y_d^({k}) {size:.3g}, "
                                     "beyond the single precision of the firmware's "
                                     f"reference ({FLT_MAX:.6g})")
        nyquist = math.pi * self.substeps / ts
        for j, w in enumerate(self.disturbance.get("sine_omega_rad_s", [])):
            if not abs(w) < nyquist:
                raise ValueError(f"{self.path}: disturbance.sine_omega_rad_s[{j}]: {w:g} rad/s "
                                 "is not below the Nyquist frequency of the plant's "
                                 f"integration, pi * substeps / ts_s = {nyquist:.6g} rad/s"
                                 f"{period}")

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
    data = files.load_toml(path, "scenario file")
    sc = schema.validate(scenario_schema.ScenarioFile, data, path)
    _pulses_in_the_run(path, sc)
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
        _check_plant_file(path, plant)
    return Scenario(path=path, name=sc.name or path.stem, description=sc.description,
                    duration_s=sc.duration_s, substeps=sc.substeps, transient_s=sc.transient_s,
                    params_path=params_path, plant=plant,
                    reference=sc.reference.model_dump(exclude={"comment"}),
                    disturbance=sc.disturbance.model_dump(), cases=cases)


def _pulses_in_the_run(path: Path, sc: scenario_schema.ScenarioFile) -> None:
    """Every pulse starts within the run (ValueError naming the pulse otherwise)."""
    tables = [("disturbance.pulses", sc.disturbance.pulses)]
    tables += [(f"cases[{i}].pulses", c.pulses) for i, c in enumerate(sc.cases)]
    for where, pulses in tables:
        for j, q in enumerate(pulses):
            if not q.start_s < sc.duration_s:
                raise ValueError(f"{path}: {where}[{j}].start_s: {q.start_s:g} s is not within "
                                 f"the run (duration_s = {sc.duration_s:g} s)")


def _check_plant_file(path: Path, plant: dict[str, Any]) -> None:
    """The plant file a scenario names, read as a file from someone else (bounded, a
    regular file), and the scenario's parameter values against the parameters it declares:
    a wrong name is the scenario's mistake (ValueError naming the scenario, plant.file or
    plant.parameters). A file that does not exist is left to plantfile.find() to report."""
    file = plant_file_path(str(plant["file"]))
    if not os.path.lexists(file):
        return
    try:
        data = files.load_toml(file, "plant file")
    except ValueError as exc:
        raise ValueError(f"{path}: plant.file: {exc}") from None
    declared = data.get("parameters")
    check_parameter_names(plant.get("parameters", {}),
                          declared if isinstance(declared, dict) else {}, file, path)
