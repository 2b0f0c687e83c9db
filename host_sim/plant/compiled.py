"""A plant file's f and g compiled to C, for the campaign's chunk loop (tools/c/ctl_chunk.c).

The C is the one-run SIL's own Python code for f and g (plantfile's math printer: the same
expression tree, term order and parentheses, small integer powers as products) with only its
atoms spelt for C: numbers as doubles, states and parameters as X[i] and P[i], abs as fabs,
sign, Min and Max as the same comparisons Python makes, x**y as pow. CPython's floats are C
doubles and its math module calls the same libm, so the compiled f and g give the one-run
SIL's values bit for bit (tests/py/test_compiled_plant.py checks every library plant and
every function an expression may use).

The shared object is built with the system's C compiler (`cc`, or $CC) at first use and
cached by the hash of its source, compiler and flags under $RBFCTL_CACHE (default
~/.cache/rbfctl/plants). A plant given as `python = "module:Class"`, or one whose code has
anything else, keeps the numpy path: `load` says why.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import sympy

from host_sim.plant.plantfile import PlantModel, _MathPrinter

SYMBOL = "rbf_plant_fg"
FG = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
FLAGS = ["-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-shared"]
COMPILE_SECONDS = 60.0
_C_NAMES = {"sin", "cos", "tan", "tanh", "atan", "exp", "log", "sqrt", "fabs", "copysign",
            "pow", "py_max", "py_min", "X", "P"}

_PRELUDE = """#include <math.h>
/* Python's max(a, b) and min(a, b): the first unless the second is greater (less). */
static double py_max(double a, double b) { return (b > a) ? b : a; }
static double py_min(double a, double b) { return (b < a) ? b : a; }
void rbf_plant_fg(const double *X, const double *P, double *f, double *g);
void rbf_plant_fg(const double *X, const double *P, double *f, double *g)
{
"""


class _CPrinter(_MathPrinter):
    """plantfile's math printer with C atoms (the structure it prints is untouched)."""

    def __init__(self, names: dict[str, str]) -> None:
        super().__init__({"fully_qualified_modules": False, "inline": True,
                          "allow_unknown_functions": True})
        self.names = names

    def _print_Symbol(self, expr: sympy.Symbol) -> str:  # noqa: N802
        return self.names[expr.name]

    def _print_Integer(self, expr: sympy.Integer) -> str:  # noqa: N802
        return f"{expr.p}.0"

    def _print_Rational(self, expr: sympy.Rational) -> str:  # noqa: N802
        return f"{expr.p}.0/{expr.q}.0"

    def _print_Half(self, expr: sympy.Rational) -> str:  # noqa: N802
        return self._print_Rational(expr)

    def _print_Pi(self, expr: Any) -> str:  # noqa: N802
        return "3.141592653589793"  # repr(math.pi)

    def _print_Exp1(self, expr: Any) -> str:  # noqa: N802
        return "2.718281828459045"  # repr(math.e)

    def _print_Abs(self, expr: Any) -> str:  # noqa: N802
        return f"fabs({self._print(expr.args[0])})"

    def _print_sign(self, expr: Any) -> str:
        a = self._print(expr.args[0])
        return f"(({a}) == 0.0 ? 0.0 : copysign(1.0, {a}))"

    def _fold(self, name: str, expr: Any) -> str:
        out = self._print(expr.args[0])
        for a in expr.args[1:]:  # Python's max(a, b, c) compares left to right
            out = f"{name}({out}, {self._print(a)})"
        return out

    def _print_Max(self, expr: Any) -> str:  # noqa: N802
        return self._fold("py_max", expr)

    def _print_Min(self, expr: Any) -> str:  # noqa: N802
        return self._fold("py_min", expr)

    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:  # noqa: N802
        text = super()._print_Pow(expr, rational=rational)
        if "**" not in text:
            return text  # a product, a division or sqrt: as the one-run SIL computes it
        return f"pow({self._print(expr.base)}, {self._print(expr.exp)})"


def c_source(model: PlantModel) -> tuple[str | None, str]:
    """The C source of f and g, or None and the reason the plant keeps the numpy path."""
    if model.f_expr is None or model.g_expr is None:
        return None, "a python = \"module:Class\" plant: the numpy path"
    names = {f"x{i + 1}": f"X[{i}]" for i in range(model.order)}
    names.update({k: f"P[{j}]" for j, k in enumerate(model.spec.parameters)})
    printer = _CPrinter(names)
    try:
        f, g = printer.doprint(model.f_expr), printer.doprint(model.g_expr)
    except (KeyError, TypeError, ValueError, RecursionError) as e:
        return None, f"f or g cannot be written as C ({type(e).__name__}: {e}): the numpy path"
    words = set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", f + " " + g)) - {"e"}  # 1e-05
    if not words <= _C_NAMES or " if " in f + g or "**" in f + g:
        return None, (f"f or g uses {sorted(words - _C_NAMES) or 'a construct'} that has no "
                      "C spelling here: the numpy path")
    return _PRELUDE + f"    *f = {f};\n    *g = {g};\n}}\n", "compiled C"


def cache_dir() -> Path:
    """Where compiled plants are kept ($RBFCTL_CACHE, default ~/.cache/rbfctl/plants)."""
    root = os.environ.get("RBFCTL_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "rbfctl" / "plants"


def _compiler() -> str | None:
    cc = os.environ.get("CC") or "cc"
    return shutil.which(cc) or shutil.which("gcc")


def build(source: str) -> tuple[Path | None, str]:
    """The shared object for source (compiled now, or from the cache); None and why not."""
    cc = _compiler()
    if cc is None:
        return None, "no C compiler (cc or $CC): the numpy path"
    try:
        version = subprocess.run([cc, "--version"], capture_output=True, text=True,
                                 timeout=COMPILE_SECONDS).stdout.splitlines()[:1]
    except (OSError, subprocess.SubprocessError) as e:
        return None, f"{cc} --version failed ({e}): the numpy path"
    key = hashlib.sha256("\n".join([source, *version, *FLAGS]).encode()).hexdigest()[:24]
    where = cache_dir()
    so = where / f"plant-{key}.so"
    if so.is_file():
        return so, "compiled C (cached)"
    try:
        where.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=where) as tmp:
            src = Path(tmp) / "plant.c"
            src.write_text(source)
            out = Path(tmp) / "plant.so"
            r = subprocess.run([cc, *FLAGS, str(src), "-o", str(out), "-lm"],
                               capture_output=True, text=True, timeout=COMPILE_SECONDS)
            if r.returncode != 0:
                first = (r.stderr.strip().splitlines() or ["no message"])[0]
                return None, f"{cc} refused the plant's C ({first}): the numpy path"
            os.replace(out, so)  # whole or not at all, for a campaign's other workers too
    except (OSError, subprocess.SubprocessError) as e:
        return None, f"cannot compile the plant in {where} ({e}): the numpy path"
    return so, "compiled C"


def load(model: PlantModel) -> tuple[Any, str]:
    """f and g as a C function (FG: X, P, &f, &g) and how the plant runs ("compiled C" or
    the reason for the numpy path, with None)."""
    source, why = c_source(model)
    if source is None:
        return None, why
    so, why = build(source)
    if so is None:
        return None, why
    lib = ctypes.CDLL(str(so))
    fn = FG((SYMBOL, lib))
    fn._lib = lib  # type: ignore[attr-defined]  # the library lives as long as fn
    return fn, why
