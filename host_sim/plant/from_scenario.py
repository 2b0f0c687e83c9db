"""The plant a scenario's [plant] table names: a plant file, or one of the built-in models
(the paper's mass-spring-damper, a linear chain of any order)."""
from __future__ import annotations

from host_sim.plant.dynamics import LinearChain, MassSpringDamper, PhaseVariablePlant


def make_plant(spec: dict) -> tuple[PhaseVariablePlant, object]:
    """Build a plant from a scenario's [plant] table; returns (plant, model)."""
    model_name = spec.get("model")
    if model_name == "file":
        from host_sim.plant.plantfile import find  # sympy: loaded only for a plant file
        m = find(str(spec["file"]))
        return m.plant(spec.get("parameters")), m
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
