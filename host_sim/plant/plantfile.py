"""Plant files: a phase-variable plant of order 1..4 described in TOML, without Python.

x1' = x2, ..., x_{n-1}' = x_n, x_n' = f(x, p) + g(x, p) u + d, where f and g are expressions in
the states x1..xn and the named parameters p (host_sim/schemas/plant.py has the schema;
host_sim/plants/ the library). A plant file is input from someone else: it is read with
host_sim.support.files (a regular file, bounded), its expressions are bounded and parsed by
host_sim.plant.expressions (sympy under a time limit), then lambdified, once with math (for
the simulation, on floats) and once with numpy (for training and the checks, on arrays of
samples). A plant that expressions cannot describe names a Python class instead,
python = "package.module:Class" (host_sim.plant.python_plant), with this protocol:

    class MyPlant:
        def f(self, x, p): ...   # x: the n states (floats or numpy arrays), p: name -> value
        def g(self, x, p): ...   # both return a float, or an array like x[0]

Both kinds are checked on load over the whole operating region and the parameter ranges
(host_sim.plant.region_check): f finite, g of one sign and away from zero, and for
expressions no denominator, log, root or tan that leaves its domain. The parameter values a
scenario gives are checked the same way over the region when a plant is made of them.
Every failure is one ValueError naming the file, the table and the field.
"""
from __future__ import annotations

import itertools
import keyword
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from host_sim.plant import expressions, python_plant
from host_sim.plant import region_check as rc
from host_sim.plant.dynamics import PhaseVariablePlant
from host_sim.plant.expressions import FUNCTIONS, parse_expression
from host_sim.schemas.plant import PlantFile, validate
from host_sim.support.files import load_toml
from host_sim.support.paths import PLANTS

__all__ = ["FUNCTIONS", "LIBRARY", "MAX_CORNERS", "PlantModel", "check_model", "find",
           "lambdify", "library", "load", "parse_expression"]

LIBRARY = PLANTS
MAX_CORNERS = 20_000  # corners(): beyond this (many parameters), a sample of them
_RESERVED = set(FUNCTIONS) | {"Integer", "Float", "Rational", "Symbol"}


class _IntegerPowers(PythonCodePrinter):
    """Small integer powers as products, x**3 -> (x*x*x), x**-1 -> (1/(x)): the same
    arithmetic on floats and on arrays (numpy's printer would write m**(-1.0), a pow() where
    math's writes a division), and no libm pow(), about 100 ns for a negative base."""

    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:  # noqa: N802
        e = expr.exp
        if e.is_Integer and 1 <= abs(int(e)) <= 6:
            base = self.parenthesize(expr.base, sympy.printing.precedence.PRECEDENCE["Atom"])
            prod = "*".join([base] * abs(int(e)))
            return f"({prod})" if int(e) > 0 else f"(1/({prod}))"
        return super()._print_Pow(expr, rational=rational)


class _MathPrinter(_IntegerPowers, PythonCodePrinter):
    """lambdify's printer for modules="math", with products for integer powers."""


class _NumPyPrinter(_IntegerPowers, NumPyPrinter):
    """lambdify's printer for modules="numpy", with products for integer powers."""


Func = Callable[..., Any]


def lambdify(args: list[sympy.Symbol], expr: sympy.Expr, modules: str) -> Func:
    """sympy.lambdify for "math" (floats) or "numpy" (arrays), integer powers as products."""
    cls = _MathPrinter if modules == "math" else _NumPyPrinter
    printer = cls({"fully_qualified_modules": False, "inline": True,  # as lambdify's own
                   "allow_unknown_functions": True})
    return sympy.lambdify(args, expr, modules=modules, printer=printer)


def _states_at(x: Sequence[Any]) -> str:
    return ", ".join(f"x{i + 1}={float(v):.6g}" for i, v in enumerate(x)
                     if np.ndim(v) == 0) or "arrays of states"


@dataclass
class PlantModel:
    """A loaded plant file: its description and f(x, p), g(x, p) for floats and arrays."""

    path: Path
    spec: PlantFile
    f: Func   # f(x, p) with x a sequence of n floats (or arrays), p a name -> value mapping
    g: Func
    f_expr: sympy.Expr | None = None
    g_expr: sympy.Expr | None = None
    fast: tuple[Func, Func] | None = None  # f, g lambdified with math: (x1..xn, p1..pm)
    vector: tuple[Func, Func] | None = None  # f, g lambdified with numpy: (x1..xn, p1..pm)
    instance: Any = None  # the python = "module:Class" plant's instance
    hazards: list[Any] | None = field(default=None, repr=False)  # check_model's, once
    checked: set[tuple[tuple[str, float], ...]] = field(default_factory=set, repr=False)
    # the parameter values plant() has checked

    def depends_on_state(self, which: str) -> bool:
        """Whether f ('f') or g ('g') depends on the states (True when unknown: a class)."""
        expr = self.f_expr if which == "f" else self.g_expr
        if expr is None:
            return True
        return bool({str(s) for s in expr.free_symbols} & {f"x{i + 1}" for i in
                                                           range(self.order)})

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def order(self) -> int:
        return self.spec.order

    def nominal(self) -> dict[str, float]:
        """The nominal parameter values."""
        return {k: v.nominal for k, v in self.spec.parameters.items()}

    def values(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        """Nominal values with some replaced (an unknown name or a value that is no finite
        number is an error)."""
        out = self.nominal()
        for k, v in (overrides or {}).items():
            if k not in out:
                raise ValueError(f"{self.path}: no parameter {k!r}; the parameters are "
                                 f"{sorted(out)}")
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"{self.path}: parameters: {k} = {v!r} is not a "
                                 "number") from None
            if not math.isfinite(out[k]):
                raise ValueError(f"{self.path}: parameters: {k} = {out[k]} is not a finite "
                                 "number")
        return out

    def _failed(self, which: str, x: Sequence[Any], exc: BaseException) -> ValueError:
        where = "dynamics" if self.f_expr is not None else "python"
        return ValueError(f"{self.path}: {where}.{which} cannot be evaluated at "
                          f"{_states_at(x)}: {type(exc).__name__}: {exc}")

    def plant(self, values: Mapping[str, float] | None = None) -> PhaseVariablePlant:
        """The simulation plant with these parameter values (default: nominal); values that
        are not the nominal ones are checked over the region first."""
        p = self.values(values)
        nominal = self.nominal()
        changed = {k: v for k, v in p.items() if v != nominal[k]}
        key = tuple(sorted(p.items()))
        if changed and key not in self.checked:
            check_model(self, p, shown=changed)
            self.checked.add(key)
        if self.fast is not None:  # positional, parameters bound: about twice as fast
            fm, gm = self.fast
            pv = [p[k] for k in self.spec.parameters]

            def f(x: Sequence[float]) -> float:
                try:
                    return fm(*x, *pv)
                except (ArithmeticError, ValueError) as exc:
                    raise self._failed("f", x, exc) from None

            def g(x: Sequence[float]) -> float:
                try:
                    return gm(*x, *pv)
                except (ArithmeticError, ValueError) as exc:
                    raise self._failed("g", x, exc) from None

            return PhaseVariablePlant(self.order, f, g, name=self.name)
        fc, gc = self.f, self.g

        def fp(x: Sequence[float]) -> float:
            try:
                return fc(x, p)
            except Exception as exc:  # noqa: BLE001 - the plant class's own code
                raise self._failed("f", x, exc) from None

        def gp(x: Sequence[float]) -> float:
            try:
                return gc(x, p)
            except Exception as exc:  # noqa: BLE001
                raise self._failed("g", x, exc) from None

        return PhaseVariablePlant(self.order, fp, gp, name=self.name)

    def corners(self) -> list[tuple[list[float], dict[str, float]]]:
        """States and parameter values at every corner (and centre) of region and ranges,
        each value once per axis; where there are more than MAX_CORNERS, the lowest and the
        highest corner, the centre (at the nominal values) and random corners and centres
        (seed 0) instead."""
        axes = [list(dict.fromkeys([s.region[0], s.region[1], 0.5 * (s.region[0] +
                                                                    s.region[1])]))
                for s in self.spec.states]
        names = list(self.spec.parameters)
        axes += [list(dict.fromkeys([*self.spec.parameters[k].range,
                                     self.spec.parameters[k].nominal])) for k in names]
        n = self.order
        if math.prod(len(a) for a in axes) <= MAX_CORNERS:
            points = [list(c) for c in itertools.product(*axes)]
        else:
            rng = np.random.default_rng(0)
            points = [[a[0] for a in axes], [a[1] if len(a) > 1 else a[0] for a in axes],
                      [a[-1] for a in axes]]
            points += [[a[int(rng.integers(len(a)))] for a in axes]
                       for _ in range(MAX_CORNERS - len(points))]
        return [(c[:n], dict(zip(names, c[n:]))) for c in points]


def _caller(fm: Func, fn: Func, names: list[str], model: Callable[[], PlantModel],
            which: str) -> Func:
    def call(x: Sequence[Any], p: Mapping[str, float]) -> Any:
        args = list(x) + [p[k] for k in names]
        if isinstance(x, np.ndarray) or any(isinstance(v, np.ndarray) for v in x):
            return np.broadcast_to(fn(*args), np.shape(x[0])).astype(float)
        try:
            return fm(*args)
        except (ArithmeticError, ValueError) as exc:
            raise model()._failed(which, x, exc) from None

    return call


def _space(model: PlantModel, values: Mapping[str, float] | None) -> rc.Space:
    """The states' region and the parameters' ranges (or the values, each fixed)."""
    boxes: list[tuple[float, float, list[float]]] = [(s.region[0], s.region[1], [])
                                                      for s in model.spec.states]
    wide = [f"states[{i}].region" for i, s in enumerate(model.spec.states)
            if not math.isfinite(s.region[1] - s.region[0])]
    wide += [f"parameters.{k}.range" for k, par in model.spec.parameters.items()
             if not math.isfinite(par.range[1] - par.range[0])]
    if wide:
        raise ValueError(f"{model.path}: {wide[0]}: wider than a double holds (1.8e308)")
    for k, par in model.spec.parameters.items():
        if values is None:
            boxes.append((par.range[0], par.range[1], [par.nominal]))
        else:
            boxes.append((values[k], values[k], []))
    names = [f"x{i + 1}" for i in range(model.order)] + list(model.spec.parameters)
    return rc.make_space(names, boxes)


def _columns(fn: Func) -> rc.Fn:
    """A function of (x1..xn, p1..pm) as the region check calls it: one array per axis."""
    return lambda cols: fn(*cols)


def check_model(model: PlantModel, values: Mapping[str, float] | None = None,
                shown: Mapping[str, float] | None = None) -> None:
    """f and g over the operating region and the parameter ranges, or over the region at
    the parameter values given (shown: the ones to name in a message); ValueError naming
    the file, the field, the function and the point."""
    prefix = str(model.path)
    if shown:
        prefix += ": with " + ", ".join(f"{k}={float(v):g}" for k, v in shown.items())
    sp = _space(model, values)
    pts = rc.samples(sp)
    n, names = model.order, list(model.spec.parameters)
    p = dict(values) if values is not None else model.nominal()
    centre = [0.5 * (s.region[0] + s.region[1]) for s in model.spec.states]
    if model.f_expr is not None and model.g_expr is not None:
        exprs = {"f": model.f_expr, "g": model.g_expr}
        where = {w: f"{prefix}: dynamics.{w}" for w in exprs}
        syms = [sympy.Symbol(s, real=True) for s in sp.names]

        def idx(e: sympy.Expr) -> tuple[int, ...]:
            return tuple(i for i, s in enumerate(syms) if s in e.free_symbols)

        with expressions.time_limit(rc.CHECK_SECONDS, prefix + ": dynamics", "the region check"):
            if model.hazards is None:
                found = []
                for w, e in exprs.items():
                    for kind, term, outer in expressions.hazards(e):
                        axis = syms.index(term) if term in syms else None
                        found.append(rc.Hazard(w, kind, str(term), str(outer),
                                               _columns(lambdify(syms, term, "numpy")),
                                               idx(term), axis))
                model.hazards = found
            assert model.vector is not None
            fns = {"f": _columns(model.vector[0]), "g": _columns(model.vector[1])}
            rc.check(sp, pts, where, fns, {w: idx(e) for w, e in exprs.items()}, model.hazards)
        for w in exprs:  # the simulation's functions, once, at the centre (a named error)
            v = getattr(model, w)(centre, p)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{where[w]}: {w} is {v!r} at {_states_at(centre)}, not a "
                                 "finite number")
    else:
        spec = str(model.spec.python)
        label = f"{prefix}: python = {spec!r}"
        with expressions.time_limit(python_plant.CLASS_SECONDS, label, "the plant class"):
            states = pts[:, :n]
            python_plant.check_shapes(model.instance, spec, prefix, centre, p, states)
            fns = {w: python_plant.sample_function(model.instance, w, n, names,
                                                   f"{label}: {w}(x, p)") for w in ("f", "g")}
            every = tuple(range(len(sp.names)))
            rc.check(sp, pts, {"f": label, "g": label}, fns, {"f": every, "g": every}, [])


def _expression_model(path: Path, spec: PlantFile) -> PlantModel:
    assert spec.dynamics is not None
    for k in spec.parameters:
        if keyword.iskeyword(k) or k in _RESERVED:
            raise ValueError(f"{path}: parameters.{k}: {k!r} is a Python keyword or a name an "
                             "expression uses: name the parameter otherwise")
    xs = [sympy.Symbol(f"x{i + 1}", real=True) for i in range(spec.order)]
    ps = [sympy.Symbol(k, real=True) for k in spec.parameters]
    symbols = {str(s): s for s in xs + ps}
    out: dict[str, Any] = {}
    for w in ("f", "g"):
        where = f"{path}: dynamics.{w}"
        with expressions.time_limit(expressions.PARSE_SECONDS, where):
            e = parse_expression(getattr(spec.dynamics, w), symbols, where)
            try:
                out[w] = (e, lambdify(xs + ps, e, modules="math"),
                          lambdify(xs + ps, e, modules="numpy"))
            except (Exception, RecursionError) as exc:  # noqa: BLE001 - sympy's printers
                raise ValueError(f"{where}: cannot compile {expressions.short(str(e))}: "
                                 f"{type(exc).__name__}: {exc}") from None
    names = [str(p) for p in ps]
    box: list[PlantModel] = []
    (fe, fm, fn), (ge, gm, gn) = out["f"], out["g"]
    model = PlantModel(path, spec, _caller(fm, fn, names, lambda: box[0], "f"),
                       _caller(gm, gn, names, lambda: box[0], "g"), fe, ge, (fm, gm), (fn, gn))
    box.append(model)
    return model


def load(path: str | Path) -> PlantModel:
    """Read, compile and check a plant file (ValueError names the file and what is wrong)."""
    path = Path(path)
    spec = validate(load_toml(path, "plant file"), path)
    if spec.dynamics is not None:
        model = _expression_model(path, spec)
    else:
        assert spec.python is not None
        obj = python_plant.instantiate(spec.python, str(path))
        model = PlantModel(path, spec, obj.f, obj.g, instance=obj)
    check_model(model)
    return model


def library() -> list[PlantModel]:
    """Every plant of the library (host_sim/plants/*.toml), by name."""
    return sorted((load(p) for p in LIBRARY.glob("*.toml")), key=lambda m: m.name)


def find(name_or_path: str) -> PlantModel:
    """A plant file by path, or a library plant by name."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return load(p)
    lib = LIBRARY / f"{name_or_path}.toml"
    if lib.exists():
        return load(lib)
    names = sorted(q.stem for q in LIBRARY.glob("*.toml"))
    raise ValueError(f"{name_or_path}: neither a plant file nor a library plant "
                     f"({', '.join(names)})")
