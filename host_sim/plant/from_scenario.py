"""The plant a scenario's [plant] table names: a plant file, or one of the built-in models
(the paper's mass-spring-damper, a linear chain of any order); and the checks of the table
against its plant file that are the scenario's to answer for (parameter names)."""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from host_sim.plant.dynamics import LinearChain, MassSpringDamper, PhaseVariablePlant
from host_sim.schemas.common import closest_key
from host_sim.support.paths import PLANTS


def plant_file_path(name_or_path: str) -> Path:
    """The file host_sim.plant.plantfile.find() reads for a [plant] file = ...: a path (a
    .toml, or anything that exists), else the library plant of that name (which may not
    exist: find() says so)."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return p
    return PLANTS / f"{name_or_path}.toml"


def check_parameter_names(given: Iterable[str], declared: Iterable[str], plant: str | Path,
                          source: str | Path | None = None) -> None:
    """Each name of a [plant] parameters table must be a parameter the plant file declares;
    ValueError naming source (the scenario), the table and the key, with the closest name
    and the plant's names, otherwise."""
    names = sorted(declared)
    for key in given:
        if key in names:
            continue
        close = closest_key(str(key), names)
        hint = f"; did you mean '{close}'?" if close else ""
        listed = ", ".join(names) if names else "none"
        where = f"{source}: plant.parameters" if source is not None else "plant.parameters"
        raise ValueError(f"{where}: unknown parameter '{key}'{hint} (the parameters of "
                         f"{plant} are {listed})")


def make_plant(spec: Mapping[str, Any], source: str | Path | None = None
               ) -> tuple[PhaseVariablePlant, object]:
    """Build a plant from a scenario's [plant] table; returns (plant, model). source, the
    scenario, is what a wrong parameter name is reported against."""
    model_name = spec.get("model")
    if model_name == "file":
        from host_sim.plant.plantfile import find  # sympy: loaded only for a plant file
        m = find(str(spec["file"]))
        values = spec.get("parameters") or {}
        check_parameter_names(values, m.spec.parameters, m.path, source)
        return m.plant(values), m
    if model_name == "msd":
        try:
            model: object = MassSpringDamper(m=float(spec["m"]), b=float(spec["b"]),
                                             k0=float(spec["k0"]), k1=float(spec["k1"]),
                                             k=float(spec.get("k", 1.0)))
        except KeyError as exc:
            raise ValueError(f"[plant] model 'msd' needs m, b, k0, k1 (and optional k): "
                             f"missing {exc}") from None
        return model.plant(), model  # type: ignore[attr-defined]
    if model_name == "linear":
        if "a" not in spec or "b" not in spec:
            raise ValueError("[plant] model 'linear' needs a = [a1, ..., an] and b")
        chain = LinearChain(a=tuple(float(v) for v in spec["a"]), b=float(spec["b"]))
        return chain.plant(), chain
    raise ValueError(f"[plant] model must be 'file', 'msd' or 'linear', got {model_name!r}")
