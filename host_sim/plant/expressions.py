"""A plant file's expressions, read as input from someone else: bounded before sympy sees
them, parsed by sympy under a time limit, and every failure one ValueError naming the field.

Before sympy: the text is at most MAX_CHARS characters and MAX_TOKENS tokens of numbers,
declared names, FUNCTIONS and arithmetic (no attribute, subscript, lambda or anything else
for eval to abuse); numbers are decimal, finite, of at most MAX_DIGITS digits; operations
nest at most MAX_DEPTH deep; and every power is one sympy evaluates at once: a power of
numbers has a whole exponent of at most MAX_EXPONENT and no power in its base or exponent
(sympy works 9**9**9 and 10**10**10 out exactly, for longer than a test waits, in C code
that no signal interrupts), and a constant exponent of anything else is a number of at most
MAX_EXPONENT. After sympy: no exact number beyond a double's range, nothing infinite or
complex. The parse runs under time_limit (SIGALRM in the main thread; elsewhere the bounds
above are what holds it), and RecursionError, MemoryError, OverflowError and whatever else
sympy raises become the ValueError.
"""
from __future__ import annotations

import ast
import io
import math
import os
import re
import signal
import threading
import time
import tokenize
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import sympy
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

FUNCTIONS: dict[str, Any] = {
    "sqrt": sympy.sqrt, "exp": sympy.exp, "log": sympy.log, "sin": sympy.sin,
    "cos": sympy.cos, "tan": sympy.tan, "tanh": sympy.tanh, "atan": sympy.atan,
    "Abs": sympy.Abs, "sign": sympy.sign, "Min": sympy.Min, "Max": sympy.Max, "pi": sympy.pi,
}
ARITY = {"log": (1, 2), "Min": (1, 8), "Max": (1, 8)}  # the others take one argument
MAX_CHARS = 2000      # the library's longest expression has 45
MAX_TOKENS = 400
MAX_DEPTH = 20        # operations inside operations (a chain of + - or of * / counts once)
MAX_DIGITS = 30
MAX_EXPONENT = 64
MAX_BITS = 1023       # an exact integer or fraction beyond this is no double
PARSE_SECONDS = 2.0   # sympy's parse and lambdify of one expression (the library's: ~10 ms)
TIME_SCALE_VAR = "HOST_SIM_TIME_SCALE"  # multiplies every time limit of a load (slow machines)
MAX_TIME_SCALE = 1000.0

_OPERATORS = {"+", "-", "*", "/", "**", "(", ")", ","}
_DECIMAL = re.compile(r"^(\d[\d_]*)?(\.[\d_]*)?([eE][+-]?\d[\d_]*)?$")
_STATE = re.compile(r"^x\d+$")
_SKIP = (tokenize.NEWLINE, tokenize.NL, tokenize.ENDMARKER)


class _OutOfTime(BaseException):
    """The time limit's alarm: a BaseException, so no `except Exception` swallows it."""


def time_scale() -> float:
    """The factor HOST_SIM_TIME_SCALE puts on every time limit of a load: 1 when unset, a
    number in [1, MAX_TIME_SCALE] otherwise. The limits are wall clock, set for a machine of
    today; an emulated one (qemu tcg runs at about 1.5 % of real speed, and tools/vm sets
    100) or a heavily loaded one needs them longer. A bad value is a ValueError naming it."""
    text = os.environ.get(TIME_SCALE_VAR, "").strip()
    if not text:
        return 1.0
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 1.0 <= value <= MAX_TIME_SCALE:  # also refuses nan
        raise ValueError(f"{TIME_SCALE_VAR}={short(text)!r}: give a number from 1 to "
                         f"{MAX_TIME_SCALE:g} (the factor on a load's time limits), or unset it")
    return value


@contextmanager
def time_limit(seconds: float, where: str, what: str = "sympy") -> Iterator[None]:
    """Raise ValueError naming where if the block takes longer than seconds times
    time_scale() (wall clock). SIGALRM with setitimer, in the main thread only (signals are
    delivered there): in any other thread the block runs unbounded. The previous handler
    and timer are restored."""
    seconds *= time_scale()
    if threading.current_thread() is not threading.main_thread() or \
            not hasattr(signal, "setitimer"):
        yield
        return
    done = False

    def on_alarm(signum: int, frame: Any) -> None:
        if not done:
            raise _OutOfTime()

    outer, interval = signal.getitimer(signal.ITIMER_REAL)
    previous = signal.signal(signal.SIGALRM, on_alarm)
    start = time.monotonic()
    try:
        try:
            signal.setitimer(signal.ITIMER_REAL, seconds)
            yield
        finally:
            done = True
            signal.setitimer(signal.ITIMER_REAL, 0)
    except _OutOfTime:
        raise ValueError(f"{where}: {what} took more than {seconds:g} s") from None
    finally:
        signal.signal(signal.SIGALRM, previous if previous is not None else signal.SIG_DFL)
        if outer > 0:  # someone else's timer was running: give it what is left
            signal.setitimer(signal.ITIMER_REAL,
                             max(outer - (time.monotonic() - start), 1e-6), interval)


def short(text: str, n: int = 60) -> str:
    """text for a message: at most n characters."""
    return text if len(text) <= n else text[: n - 3] + "..."


def _number(tok: str, where: str) -> None:
    """A decimal number of at most MAX_DIGITS digits whose value is a finite double."""
    low = tok.lower()
    if "j" in low:
        raise ValueError(f"{where}: complex number {tok!r}")
    if low.startswith(("0x", "0o", "0b")) or not _DECIMAL.match(tok):
        raise ValueError(f"{where}: {short(tok)!r}: write numbers in decimal")
    digits = sum(c.isdigit() for c in tok)
    if digits > MAX_DIGITS:
        raise ValueError(f"{where}: the number {short(tok)!r} has {digits} digits, more than a "
                         f"number may have ({MAX_DIGITS})")
    if not math.isfinite(float(tok)):
        raise ValueError(f"{where}: {tok!r} is not a finite number (beyond a double's range)")


def check_tokens(text: str, names: set[str], where: str) -> None:
    """Only numbers, the declared names, FUNCTIONS and arithmetic, and not too many."""
    if len(text) > MAX_CHARS:
        raise ValueError(f"{where}: the expression is {len(text)} characters long, more than "
                         f"an expression may be ({MAX_CHARS})")
    try:
        tokens = [t for t in tokenize.generate_tokens(io.StringIO(text).readline)
                  if t.type not in _SKIP]
    except (tokenize.TokenError, SyntaxError) as exc:
        raise ValueError(f"{where}: cannot read the expression {short(text)!r}: {exc}") from None
    if len(tokens) > MAX_TOKENS:
        raise ValueError(f"{where}: the expression has {len(tokens)} tokens, more than an "
                         f"expression may have ({MAX_TOKENS})")
    depth = top = 0
    for tok in tokens:
        if tok.type == tokenize.NUMBER:
            _number(tok.string, where)
        elif tok.type == tokenize.NAME:
            if tok.string not in names and tok.string not in FUNCTIONS:
                raise ValueError(f"{where}: unknown symbol {short(tok.string)!r} in "
                                 f"{short(text)!r}; the states are x1..xn, the parameters "
                                 f"{sorted(n for n in names if not _STATE.match(n))}, the "
                                 f"functions {sorted(FUNCTIONS)}")
        elif tok.type == tokenize.OP and tok.string in _OPERATORS:
            depth += {"(": 1, ")": -1}.get(tok.string, 0)
            top = max(top, depth)
        else:
            raise ValueError(f"{where}: {short(tok.string)!r} is not allowed in an expression "
                             f"({short(text)!r})")
    if top > MAX_DEPTH:
        raise ValueError(f"{where}: parentheses nested {top} deep, more than an expression "
                         f"may nest ({MAX_DEPTH})")


def _constant(node: ast.AST, names: set[str]) -> bool:
    """Whether node holds no state and no parameter."""
    return not any(isinstance(n, ast.Name) and n.id in names for n in ast.walk(node))


def _value(node: ast.AST) -> float | None:
    """node's value when it is numbers under + - * / only (no power, no function), else None."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return float(node.value)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _value(node.operand)
        return None if v is None else (-v if isinstance(node.op, ast.USub) else v)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult,
                                                            ast.Div)):
        a, b = _value(node.left), _value(node.right)
        if a is None or b is None or (isinstance(node.op, ast.Div) and b == 0.0):
            return None
        v = {ast.Add: a + b, ast.Sub: a - b, ast.Mult: a * b}.get(type(node.op)) \
            if not isinstance(node.op, ast.Div) else a / b
        return v if v is not None and math.isfinite(v) else None
    return None


def _power(node: ast.BinOp, names: set[str], where: str) -> None:
    """A power sympy evaluates at once (see the module's docstring)."""
    text = short(ast.unparse(node))
    if not _constant(node.right, names):
        return
    e = _value(node.right)
    if _constant(node.left, names):
        has_power = any(isinstance(n, ast.BinOp) and isinstance(n.op, ast.Pow)
                        for n in ast.walk(node.left))
        if e is None or e != int(e) or abs(e) > MAX_EXPONENT or has_power:
            raise ValueError(f"{where}: {text}: a power of numbers needs a whole exponent of "
                             f"at most {MAX_EXPONENT} and no power inside (write the value, "
                             "or sqrt(...))")
        b = _value(node.left)
        if b is not None and b != 0.0 and abs(e) * math.log10(abs(b)) > 308:
            raise ValueError(f"{where}: {text} is beyond a double's range (1.8e308)")
    elif e is None or abs(e) > MAX_EXPONENT:
        raise ValueError(f"{where}: {text}: the exponent of a power must be a state, a "
                         f"parameter or a number of at most {MAX_EXPONENT} in size")


def check_tree(text: str, names: set[str], where: str) -> None:
    """The syntax tree of a checked text: an expression of bounded depth, functions called
    with their number of arguments, every power one sympy evaluates at once."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        raise ValueError(f"{where}: cannot parse {short(text)!r}: "
                         f"{getattr(exc, 'msg', None) or type(exc).__name__}") from None
    deepest = 0
    stack: list[tuple[ast.AST, int, type | None]] = [(tree.body, 0, None)]
    while stack:  # depth first, without recursion: first how deep, then the rest
        node, depth, family = stack.pop()
        kids: list[tuple[ast.AST, type | None]] = []
        if isinstance(node, ast.BinOp):
            op = type(node.op)
            fam = ast.Add if op in (ast.Add, ast.Sub) else ast.Mult if op in (
                ast.Mult, ast.Div) else op
            depth = depth if fam is family and fam is not ast.Pow else depth + 1
            kids = [(node.left, fam), (node.right, None if fam is ast.Pow else fam)]
        elif isinstance(node, (ast.UnaryOp, ast.Call)):
            depth += 1
            kids = [(k, None) for k in ast.iter_child_nodes(node)]
        else:
            kids = [(k, None) for k in ast.iter_child_nodes(node)]
        deepest = max(deepest, depth)
        stack.extend((k, depth, fam) for k, fam in kids)
    if deepest > MAX_DEPTH:
        raise ValueError(f"{where}: operations nested {deepest} deep, more than an "
                         f"expression may nest ({MAX_DEPTH})")
    for node in ast.walk(tree.body):
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            _power(node, names, where)
        elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult,
                                                                  ast.Div)):
            pass
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            pass
        elif isinstance(node, ast.Call):
            fn = node.func.id if isinstance(node.func, ast.Name) else "?"
            if fn not in FUNCTIONS or fn == "pi" or node.keywords:
                raise ValueError(f"{where}: {short(fn)} is not a function ({short(text)!r})")
            lo, hi = ARITY.get(fn, (1, 1))
            if not lo <= len(node.args) <= hi:
                takes = f"{lo} to {hi} arguments" if hi > lo else "one argument"
                raise ValueError(f"{where}: {fn} takes {takes}, got {len(node.args)}")
        elif isinstance(node, ast.Name):
            if node.id in FUNCTIONS and node.id != "pi" and not _called(tree.body, node):
                raise ValueError(f"{where}: {node.id} is a function: write {node.id}(...)")
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
            pass
        elif not isinstance(node, (ast.operator, ast.unaryop, ast.expr_context)):
            raise ValueError(f"{where}: {short(text)!r} is not an expression (it holds a "
                             f"{type(node).__name__.lower()})")


def _called(root: ast.AST, name: ast.Name) -> bool:
    """Whether name is the function of a call in root."""
    return any(isinstance(n, ast.Call) and n.func is name for n in ast.walk(root))


def check_numbers(expr: sympy.Expr, text: str, where: str) -> None:
    """What sympy made of the text: real, finite, exact numbers within a double's range."""
    for a in expr.atoms(sympy.Number):
        if a.is_Rational and max(abs(int(a.p)).bit_length(), int(a.q).bit_length()) > MAX_BITS:
            bits = max(abs(int(a.p)).bit_length(), int(a.q).bit_length())
            raise ValueError(f"{where}: {short(text)!r} makes a number of {bits} bits, beyond "
                             "a double's range (1.8e308)")
        if a.is_Float and not math.isfinite(float(a)):
            raise ValueError(f"{where}: {short(text)!r} makes a number beyond a double's range")
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo, sympy.I):
        raise ValueError(f"{where}: {short(text)!r} is not finite or not real (it simplifies "
                         f"to {short(str(expr))})")


def parse_expression(text: str, symbols: Mapping[str, sympy.Symbol], where: str) -> sympy.Expr:
    """A sympy expression from text, in the given symbols only (ValueError naming where).
    The caller runs it under time_limit (with what it does to the result)."""
    check_tokens(text, set(symbols), where)
    check_tree(text, set(symbols), where)
    local = {**FUNCTIONS, **symbols}
    glob = {"__builtins__": {}, "Integer": sympy.Integer, "Float": sympy.Float,
            "Rational": sympy.Rational, "Symbol": sympy.Symbol}
    try:
        expr = parse_expr(text.strip(), local_dict=local, global_dict=glob,
                          transformations=standard_transformations)
    except Exception as exc:  # noqa: BLE001 - sympy's failures are of many kinds
        raise ValueError(f"{where}: cannot parse {short(text)!r}: {type(exc).__name__}: "
                         f"{short(str(exc), 200)}") from None
    if not isinstance(expr, sympy.Expr):
        raise ValueError(f"{where}: {short(text)!r} is not an expression")
    unknown = {str(s) for s in expr.free_symbols} - set(symbols)
    if unknown:
        raise ValueError(f"{where}: unknown symbols {sorted(unknown)} in {short(text)!r}")
    check_numbers(expr, text, where)
    return expr


def hazards(expr: sympy.Expr) -> list[tuple[str, sympy.Expr, sympy.Expr]]:
    """(kind, term, where it stands) for each place expr leaves its domain when term does:
    a denominator that reaches 0, a log's argument, a fractional power's base, a tan's cos."""
    out: list[tuple[str, sympy.Expr, sympy.Expr]] = []
    for node in sympy.preorder_traversal(expr):
        if isinstance(node, sympy.Pow) and node.base.free_symbols:
            e = node.exp
            if (e.is_number and e.is_negative) or (not e.is_number and not e.is_nonnegative):
                out.append(("divides", node.base, node))
            if not e.is_integer:
                out.append(("root", node.base, node))
        elif isinstance(node, sympy.log) and node.args[0].free_symbols:
            out.append(("log", node.args[0], node))
        elif isinstance(node, sympy.tan) and node.args[0].free_symbols:
            out.append(("tan", sympy.cos(node.args[0]), node))
    unique: dict[tuple[str, sympy.Expr], tuple[str, sympy.Expr, sympy.Expr]] = {}
    for h in out:
        unique.setdefault((h[0], h[1]), h)
    return list(unique.values())
