"""A plant file's python = "module:Class", read as input from someone else.

The module is imported (its top-level code runs: it is code the user named and put on the
path, as a pytest plugin is), then the attribute must be a class with methods f and g,
checked on the class before anything is called: a function (os:abort, sys:exit,
signal:pause, tempfile:mkdtemp), a module or any other object is refused by name. Only then
is the class instantiated, without arguments. Its f(x, p) and g(x, p) must serve every tool:
on floats (the simulation), on numpy arrays of samples with float parameters (host_sim
design) and with array parameters too (campaigns), returning a float or an array like
x[0]. Every failure is one ValueError naming the file and the field.
"""
from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from host_sim.plant.expressions import time_limit

CLASS_SECONDS = 10.0  # the class's construction and the calls the load makes, together


def _kind(obj: Any) -> str:
    """'a function', 'a module', 'an int': what obj is, for a message."""
    if inspect.ismodule(obj):
        return "a module"
    if inspect.isroutine(obj) or callable(obj):
        return "a function"
    name = type(obj).__name__
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"


def instantiate(spec: str, where: str) -> Any:
    """An instance of the class python = spec names (ValueError naming where otherwise)."""
    label = f"{where}: python = {spec!r}"
    mod_name, attr = spec.split(":")
    try:
        module = importlib.import_module(mod_name)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the module's own code ran
        raise ValueError(f"{label}: cannot import {mod_name} ({type(exc).__name__}: {exc}); "
                         "the module must be on the path (PYTHONPATH)") from None
    try:
        cls = getattr(module, attr)
    except Exception:  # noqa: BLE001 - a module's __getattr__ is its own code
        raise ValueError(f"{label}: {mod_name} has no attribute {attr!r}") from None
    if not inspect.isclass(cls):
        raise ValueError(f"{label} names {_kind(cls)}, not a class (python names a class with "
                         "methods f(x, p) and g(x, p), and nothing else is called)")
    for m in ("f", "g"):
        if not callable(getattr(cls, m, None)):
            raise ValueError(f"{label}: the class has no method {m}(x, p)")
    try:
        with time_limit(CLASS_SECONDS, label, f"{attr}()"):
            obj = cls()
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the class's own code
        if isinstance(exc, ValueError) and str(exc).startswith(label):
            raise
        raise ValueError(f"{label}: {attr}() raised {type(exc).__name__}: {exc}") from None
    for m in ("f", "g"):
        if not callable(getattr(obj, m, None)):
            raise ValueError(f"{label}: its instances have no method {m}(x, p)")
    return obj


def as_values(v: Any, count: int | None, label: str) -> np.ndarray:
    """A method's result as floats: a 0-d array (count None) or count samples."""
    if isinstance(v, (str, bytes)) or v is None or np.iscomplexobj(v):
        raise ValueError(f"{label} returned {type(v).__name__}, not a float or an array of "
                         "floats")
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{label} returned {type(v).__name__}, not a float or an array of "
                         "floats") from None
    if count is None:
        if a.ndim:
            raise ValueError(f"{label} returned shape {a.shape} on floats; it must return a "
                             "float there")
        return a
    try:
        return np.broadcast_to(a, (count,))
    except ValueError:
        raise ValueError(f"{label} returned shape {a.shape} for {count} samples; it must "
                         "return a float or an array like x[0]") from None


def call(obj: Any, which: str, x: Sequence[Any], p: Mapping[str, Any], count: int | None,
         label: str, how: str) -> np.ndarray:
    """obj.f or obj.g on x, p, its result checked; how says what the arguments are."""
    try:
        v = getattr(obj, which)(x, p)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the class's own code
        raise ValueError(f"{label}{how}: it raised {type(exc).__name__}: {exc}") from None
    return as_values(v, count, label)


def sample_function(obj: Any, which: str, order: int, names: Sequence[str], label: str
                    ) -> Callable[[list[np.ndarray]], np.ndarray]:
    """obj.f or obj.g as the region check calls it: one array per state and per parameter."""
    how = (" must take numpy arrays for the parameters too (p name -> array of samples, as "
           "campaigns pass it)")

    def fn(cols: list[np.ndarray]) -> np.ndarray:
        return call(obj, which, list(cols[:order]), dict(zip(names, cols[order:])),
                    len(cols[0]), label, how)

    return fn


def check_shapes(obj: Any, spec: str, where: str, centre: Sequence[float],
                 p: Mapping[str, float], states: np.ndarray) -> None:
    """f and g on floats (the simulation's call) and on arrays of samples with float
    parameters (host_sim design's), states one row per sample."""
    for which in ("f", "g"):
        label = f"{where}: python = {spec!r}: {which}(x, p)"
        call(obj, which, [float(v) for v in centre], dict(p), None, label,
             f" must take floats (x a list of {len(centre)} floats, as the simulation "
             "passes it)")
        call(obj, which, [states[:, i] for i in range(states.shape[1])], dict(p),
             len(states), label, f" must take numpy arrays (x a list of {states.shape[1]} "
             "arrays of samples, as host_sim design passes it)")
