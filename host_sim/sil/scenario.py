"""Scenario files (TOML): plant, reference, disturbance, controller file and the cases to run.

See host_sim/scenarios/paper.toml for the annotated example. A case names a variant of the
run: parameter overrides (adapt, switching, ...) and extra disturbance pulses.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from host_sim.plant.from_scenario import check_parameter_names
from host_sim.schemas import common as schema
from host_sim.schemas import scenario as scenario_schema
from host_sim.schemas.params import FLT_MAX
from host_sim.schemas.scenario import MAX_STEPS
from host_sim.sil import params as params_mod
from host_sim.sil.reference_signal import make_reference
from host_sim.support import files
from host_sim.support.paths import PLANTS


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
    order: int | None = None  # the plant's, where the load could tell it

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
        sub-steps; the controller of the plant's order, and each case's parameters (with its
        overrides and the reference) accepted by the firmware. ValueError naming the file and
        the key; duration_s is reported against duration_from (a campaign that sets it) when
        given."""
        order = params.get("order")
        if self.order is not None and order != self.order:
            raise ValueError(f"{self.path}: params: the controller is of order {order}, the "
                             f"plant of order {self.order}")
        for i, case in enumerate(self.cases):
            ts = case.overrides.get("ts_s", params.get("ts_s"))
            if not isinstance(ts, (int, float)) or not 0 < ts < FLT_MAX:  # float(10**400)
                continue  # the parameters' own check (_check_cases) says what is wrong
            ts = float(ts)
            where = (f"{self.path}: cases[{i}].overrides.ts_s: duration_s = "
                     if "ts_s" in case.overrides else f"{duration_from or self.path}: "
                     "duration_s: ")
            ratio = self.duration_s / ts  # inf at ts_s = 5e-324
            steps = round(ratio) if ratio < 1e15 else ratio
            if steps > MAX_STEPS:
                count = str(steps) if isinstance(steps, int) else f"{steps:.3g}"
                raise ValueError(f"{where}{self.duration_s:g} s at ts_s = {ts:g} s is {count} "
                                 f"steps, more than a run may have ({MAX_STEPS})")
            if steps < 1:
                raise ValueError(f"{where}{self.duration_s:g} s at ts_s = {ts:g} s is no "
                                 "step: a run needs at least one control period")
            self._check_signals(ts, int(params.get("order", 1)),
                                f" (ts_s = {ts:g} s of case {case.name})"
                                if "ts_s" in case.overrides else f" (ts_s = {ts:g} s)")
        self._check_cases(params)

    def _check_cases(self, params: dict[str, Any]) -> None:
        """Each case's parameters as run_case makes them, by the firmware's loader (check_run)."""
        seen: set[str] = set()
        for i, case in enumerate(self.cases):
            where = f"{self.path}: cases[{i}]"
            try:
                text = json.dumps(case_params(self, case, params), allow_nan=False)
            except (TypeError, ValueError):
                raise ValueError(f"{where}.overrides: a value that is not a finite number, a "
                                 "string or a boolean") from None
            if text not in seen:
                seen.add(text)
                params_mod.parse(text.encode("utf-8", "surrogatepass"),
                                 f"{where} ({case.name}), the parameters with its overrides")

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
        raise ValueError(f"{self.path}: no case {short(name)!r}; cases are "
                         f"{', '.join(c.name for c in self.cases)}")


def short(text: str, n: int = 60) -> str:
    """text for a message: at most n characters."""
    return text if len(text) <= n else text[: n - 3] + "..."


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
    params_path = Path(os.path.realpath(path.parent / sc.params))  # a loop: read's error
    plant = sc.plant.model_dump(exclude_none=True)
    if plant["model"] == "file":  # a path relative to the scenario, or a library plant's name
        plant["file"] = _plant_file(path, str(plant["file"]))
        data = _check_plant_file(path, plant)
        order = data.get("order")
        order = order if type(order) is int and 1 <= order <= 4 else None
    else:
        order = 2 if plant["model"] == "msd" else len(plant["a"])
    _one_per_state(path, order, plant.get("x0"), sc.disturbance.measurement_noise)
    return Scenario(path=path, name=sc.name or path.stem, description=sc.description,
                    duration_s=sc.duration_s, substeps=sc.substeps, transient_s=sc.transient_s,
                    params_path=params_path, plant=plant,
                    reference=sc.reference.model_dump(exclude={"comment"}),
                    disturbance=sc.disturbance.model_dump(), cases=cases, order=order)


def _plant_file(path: Path, name: str) -> str:
    """[plant] file as find() is to read it: a path relative to the scenario (anything that
    exists there, a .toml or a name with a folder in it), made absolute, else the name of a
    library plant."""
    rel = path.parent / name
    if os.path.lexists(rel) or Path(name).suffix == ".toml" or "/" in name:
        return os.path.realpath(rel)
    return name


def _one_per_state(path: Path, order: int | None, x0: list[float] | None,
                   noise: list[float]) -> None:
    """plant.x0 and disturbance.measurement_noise: one value per state of the plant."""
    if order is None:
        return
    if x0 is not None and len(x0) != order:
        raise ValueError(f"{path}: plant.x0: one value per state of the plant: {order}, got "
                         f"{len(x0)}")
    if noise and len(noise) != order:
        raise ValueError(f"{path}: disturbance.measurement_noise: one value per state of the "
                         f"plant (or none): {order}, got {len(noise)}")


def _pulses_in_the_run(path: Path, sc: scenario_schema.ScenarioFile) -> None:
    """Every pulse starts within the run (ValueError naming the pulse otherwise)."""
    tables = [("disturbance.pulses", sc.disturbance.pulses)]
    tables += [(f"cases[{i}].pulses", c.pulses) for i, c in enumerate(sc.cases)]
    for where, pulses in tables:
        for j, q in enumerate(pulses):
            if not q.start_s < sc.duration_s:
                raise ValueError(f"{path}: {where}[{j}].start_s: {q.start_s:g} s is not within "
                                 f"the run (duration_s = {sc.duration_s:g} s)")


def _check_plant_file(path: Path, plant: dict[str, Any]) -> dict[str, Any]:
    """The plant file a scenario names, read as a file from someone else (bounded, a
    regular file), and the scenario's parameter values against the parameters it declares:
    a wrong name is the scenario's mistake (ValueError naming the scenario, plant.file or
    plant.parameters, a file that is not there too). Returns the file's TOML."""
    name = str(plant["file"])
    file = Path(name) if Path(name).is_absolute() else PLANTS / f"{name}.toml"
    if not Path(name).is_absolute() and not os.path.lexists(file):
        names = ", ".join(sorted(q.stem for q in PLANTS.glob("*.toml")))
        raise ValueError(f"{path}: plant.file: {name!r} is neither a plant file next to the "
                         f"scenario nor a library plant ({names})")
    try:
        data = files.load_toml(file, "plant file")
    except ValueError as exc:
        raise ValueError(f"{path}: plant.file: {exc}") from None
    declared = data.get("parameters")
    check_parameter_names(plant.get("parameters", {}),
                          declared if isinstance(declared, dict) else {}, file, path)
    return data


def case_params(scenario: Scenario, case: Case,
                params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The parameters a case runs with: the scenario's (or params), the case's overrides, and
    the scenario's reference as the firmware's "reference" section."""
    base = params if params is not None else scenario.params()
    p = params_mod.with_overrides(base, case.overrides)
    ref = make_reference(scenario.reference)
    p["reference"] = {"amplitude": list(ref.amplitude), "omega_rad_s": list(ref.omega_rad_s),
                      "phase_rad": list(ref.phase_rad), "offset": ref.offset}
    return p
