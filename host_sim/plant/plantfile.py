"""Plant files: a phase-variable plant of order 1..4 described in TOML, without Python.

x1' = x2, ..., x_{n-1}' = x_n, x_n' = f(x, p) + g(x, p) u + d, where f and g are expressions in
the states x1..xn and the named parameters p (host_sim/schemas/plant.py has the schema;
host_sim/plants/ the library). The expressions are parsed by sympy after a check that they
hold nothing but numbers, the names the file declares, arithmetic and the functions of
FUNCTIONS; then lambdified, once with math (for the simulation, on floats) and once with numpy
(for training, on arrays of samples). A plant that expressions cannot describe names a Python
class instead, python = "package.module:Class", with this protocol:

    class MyPlant:
        def f(self, x, p): ...   # x: the n states (floats or numpy arrays), p: name -> value
        def g(self, x, p): ...   # both return a float, or an array like x[0]

Both kinds are checked on load: f and g finite, and g of one sign and away from zero, at every
corner of the operating region and of the parameter ranges (and their centres).
"""
from __future__ import annotations

import importlib
import io
import itertools
import math
import tokenize
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy
from sympy.parsing.sympy_parser import parse_expr, standard_transformations
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from host_sim.plant.dynamics import PhaseVariablePlant
from host_sim.schemas import common as schema
from host_sim.schemas.plant import PlantFile
from host_sim.support.paths import PLANTS

LIBRARY = PLANTS
FUNCTIONS: dict[str, Any] = {
    "sqrt": sympy.sqrt, "exp": sympy.exp, "log": sympy.log, "sin": sympy.sin,
    "cos": sympy.cos, "tan": sympy.tan, "tanh": sympy.tanh, "atan": sympy.atan,
    "Abs": sympy.Abs, "sign": sympy.sign, "Min": sympy.Min, "Max": sympy.Max, "pi": sympy.pi,
}
_OPERATORS = {"+", "-", "*", "/", "**", "(", ")", ","}


def _check_tokens(text: str, names: set[str], where: str) -> None:
    """Only numbers, the declared names, FUNCTIONS and arithmetic: nothing for eval to abuse."""
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, SyntaxError) as exc:
        raise ValueError(f"{where}: cannot read the expression {text!r}: {exc}") from None
    for tok in tokens:
        if tok.type in (tokenize.NEWLINE, tokenize.NL, tokenize.ENDMARKER):
            continue
        if tok.type == tokenize.NUMBER:
            if "j" in tok.string.lower():
                raise ValueError(f"{where}: complex number {tok.string!r} in {text!r}")
            continue
        if tok.type == tokenize.NAME:
            if tok.string not in names and tok.string not in FUNCTIONS:
                raise ValueError(f"{where}: unknown symbol {tok.string!r} in {text!r}; the "
                                 f"states are x1..xn, the parameters {sorted(names)}, the "
                                 f"functions {sorted(FUNCTIONS)}")
            continue
        if tok.type == tokenize.OP and tok.string in _OPERATORS:
            continue
        raise ValueError(f"{where}: {tok.string!r} is not allowed in an expression ({text!r})")


def parse_expression(text: str, symbols: Mapping[str, sympy.Symbol], where: str) -> sympy.Expr:
    """A sympy expression from text, in the given symbols only (ValueError naming where)."""
    _check_tokens(text, set(symbols), where)
    local = {**FUNCTIONS, **symbols}
    glob = {"__builtins__": {}, "Integer": sympy.Integer, "Float": sympy.Float,
            "Rational": sympy.Rational, "Symbol": sympy.Symbol}
    try:
        expr = parse_expr(text, local_dict=local, global_dict=glob,
                          transformations=standard_transformations)
    except (SyntaxError, TypeError, ValueError, ZeroDivisionError) as exc:
        raise ValueError(f"{where}: cannot parse {text!r}: {exc}") from None
    if not isinstance(expr, sympy.Expr):
        raise ValueError(f"{where}: {text!r} is not an expression")
    unknown = {str(s) for s in expr.free_symbols} - set(symbols)
    if unknown:
        raise ValueError(f"{where}: unknown symbols {sorted(unknown)} in {text!r}")
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo, sympy.I):
        raise ValueError(f"{where}: {text!r} is not finite or not real (it simplifies to "
                         f"{expr})")
    return expr


Func = Callable[..., Any]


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


def lambdify(args: list[sympy.Symbol], expr: sympy.Expr, modules: str) -> Func:
    """sympy.lambdify for "math" (floats) or "numpy" (arrays), integer powers as products."""
    cls = _MathPrinter if modules == "math" else _NumPyPrinter
    printer = cls({"fully_qualified_modules": False, "inline": True,  # as lambdify's own
                   "allow_unknown_functions": True})
    return sympy.lambdify(args, expr, modules=modules, printer=printer)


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
        """Nominal values with some replaced (an unknown name is an error)."""
        out = self.nominal()
        for k, v in (overrides or {}).items():
            if k not in out:
                raise ValueError(f"{self.path}: no parameter {k!r}; the parameters are "
                                 f"{sorted(out)}")
            out[k] = float(v)
        return out

    def plant(self, values: Mapping[str, float] | None = None) -> PhaseVariablePlant:
        """The simulation plant with these parameter values (default: nominal)."""
        p = self.values(values)
        if self.fast is not None:  # positional, parameters bound: about twice as fast
            fm, gm = self.fast
            pv = [p[k] for k in self.spec.parameters]
            return PhaseVariablePlant(self.order, lambda x: fm(*x, *pv),
                                      lambda x: gm(*x, *pv), name=self.name)
        f, g = self.f, self.g
        return PhaseVariablePlant(self.order, lambda x: f(x, p), lambda x: g(x, p),
                                  name=self.name)

    def corners(self) -> list[tuple[list[float], dict[str, float]]]:
        """States and parameter values at every corner (and centre) of region and ranges."""
        axes = [list(s.region) + [0.5 * (s.region[0] + s.region[1])] for s in self.spec.states]
        names = list(self.spec.parameters)
        prange = [list(self.spec.parameters[k].range) + [self.spec.parameters[k].nominal]
                  for k in names]
        out = []
        for xs in itertools.product(*axes):
            for ps in itertools.product(*prange) if names else [()]:
                out.append((list(xs), dict(zip(names, ps))))
        return out


def _lambdified(expr: sympy.Expr, xs: list[sympy.Symbol], ps: list[sympy.Symbol]) -> Func:
    fm = lambdify(xs + ps, expr, modules="math")
    fn = lambdify(xs + ps, expr, modules="numpy")
    return _caller(fm, fn, [str(p) for p in ps])


def _caller(fm: Func, fn: Func, names: list[str]) -> Func:
    def call(x: Sequence[Any], p: Mapping[str, float]) -> Any:
        args = list(x) + [p[k] for k in names]
        if isinstance(x, np.ndarray) or any(isinstance(v, np.ndarray) for v in x):
            return np.broadcast_to(fn(*args), np.shape(x[0])).astype(float)
        return fm(*args)

    return call


def _check(model: PlantModel) -> None:
    """f and g finite, g of one sign and away from zero, over the region and the ranges."""
    signs = set()
    for x, p in model.corners():
        try:
            fv, gv = float(model.f(x, p)), float(model.g(x, p))
        except (ValueError, ZeroDivisionError, OverflowError, TypeError) as exc:
            raise ValueError(f"{model.path}: f or g cannot be evaluated at x = {x}, p = {p}: "
                             f"{exc}") from None
        for name, v in (("f", fv), ("g", gv)):
            if not math.isfinite(v):
                raise ValueError(f"{model.path}: {name} is not finite ({v}) at x = {x}, "
                                 f"p = {p}")
        if gv == 0.0:
            raise ValueError(f"{model.path}: g is 0 at x = {x}, p = {p}; the law needs |g| "
                             ">= g_m > 0 (A1)")
        signs.add(gv > 0)
    if len(signs) > 1:
        raise ValueError(f"{model.path}: g changes sign over the operating region and the "
                         "parameter ranges; the law needs one sign (A1, A7)")


def load(path: str | Path) -> PlantModel:
    """Read, compile and check a plant file (ValueError names the file and what is wrong)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such plant file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a valid TOML file: {exc}") from None
    spec = schema.validate(PlantFile, data, path)
    n = spec.order
    xs = [sympy.Symbol(f"x{i + 1}", real=True) for i in range(n)]
    ps = [sympy.Symbol(k, real=True) for k in spec.parameters]
    symbols = {str(s): s for s in xs + ps}
    if spec.dynamics is not None:
        f_expr = parse_expression(spec.dynamics.f, symbols, f"{path}: dynamics.f")
        g_expr = parse_expression(spec.dynamics.g, symbols, f"{path}: dynamics.g")
        model = PlantModel(path, spec, _lambdified(f_expr, xs, ps), _lambdified(g_expr, xs, ps),
                           f_expr, g_expr, (lambdify(xs + ps, f_expr, modules="math"),
                                            lambdify(xs + ps, g_expr, modules="math")),
                           (lambdify(xs + ps, f_expr, modules="numpy"),
                            lambdify(xs + ps, g_expr, modules="numpy")))
    else:
        assert spec.python is not None
        mod_name, cls_name = spec.python.split(":")
        try:
            obj = getattr(importlib.import_module(mod_name), cls_name)()
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"{path}: python = {spec.python!r}: {exc}") from None
        if not (callable(getattr(obj, "f", None)) and callable(getattr(obj, "g", None))):
            raise ValueError(f"{path}: {spec.python} must have methods f(x, p) and g(x, p)")
        model = PlantModel(path, spec, obj.f, obj.g)
    _check(model)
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
