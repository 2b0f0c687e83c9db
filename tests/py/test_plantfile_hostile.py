"""Plant files as input from someone else: every bad file is one ValueError (exit 2 from the
CLI) naming the file, the table and the field (and the parameter or state), within seconds,
with nothing of it run, never a traceback, never a hang. The cases that would kill, fork,
exit or hang a process on a loader without these checks run in a subprocess."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from conftest import REPO
from host_sim.plant import plantfile

BASE = """name = "t"
source = "a test"
order = 1
states = [{ name = "x", unit = "m", region = [-1.0, 1.0] }]
[dynamics]
f = "-a*x1"
g = "b"
[parameters]
a = { nominal = 2.0, range = [1.0, 3.0] }
b = { nominal = 1.0, range = [0.5, 2.0] }
[target]
text = "none"
rms_e_max = 1.0
"""
PARAMS = ('a = { nominal = 2.0, range = [1.0, 3.0] }\n'
          'b = { nominal = 1.0, range = [0.5, 2.0] }\n')


@pytest.fixture(autouse=True)
def _unscaled_limits(monkeypatch) -> None:
    """The messages below name the limits as written: no factor from the environment."""
    monkeypatch.delenv("HOST_SIM_TIME_SCALE", raising=False)


def plant_text(f: str | None = None, g: str | None = None, params: str | None = None,
               python: str | None = None) -> str:
    """BASE with f, g, the [parameters] lines or python = "..." replaced."""
    text = BASE
    if f is not None:
        text = text.replace('f = "-a*x1"', f"f = {f!r}".replace("'", '"'))
    if g is not None:
        text = text.replace('g = "b"', f"g = {g!r}".replace("'", '"'))
    if params is not None:
        text = text.replace(PARAMS, params)
    if python is not None:
        text = text.replace('[dynamics]\nf = "-a*x1"\ng = "b"\n', f'python = "{python}"\n')
    return text


def write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def cli(*args: str, env: dict[str, str] | None = None,
        timeout: float = 30.0) -> tuple[subprocess.CompletedProcess[str], float]:
    """python -m host_sim ARGS, and how long it took (s)."""
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "host_sim", *args], capture_output=True,
                          text=True, cwd=REPO, timeout=timeout,
                          env={**os.environ, **(env or {})})
    return proc, time.monotonic() - t0


def assert_refused(proc: subprocess.CompletedProcess[str], path: Path, *words: str,
                   before: int = 0) -> str:
    """Exit 2 and one line on stderr (after before lines of progress) that names the file
    and holds every word."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()[before:]
    assert len(lines) == 1, proc.stderr[-2000:]
    assert lines[0].startswith(f"host_sim: error: {path}"), lines[0][:500]
    for w in words:
        assert w in lines[0], (w, lines[0][:500])
    return lines[0]


# 1. python = "module:attr" names a class, and nothing else is called -------------------------

@pytest.mark.parametrize("target", ["tempfile:mkdtemp", "os:abort", "sys:exit", "signal:pause",
                                    "os:fork"])
def test_python_that_names_a_function_is_refused_before_it_is_called(tmp_path,
                                                                     target: str) -> None:
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    path = write(tmp_path, plant_text(python=target))
    proc, _ = cli("plants", str(path), env={"TMPDIR": str(tmp)})
    assert_refused(proc, path, f"python = '{target}' names a function, not a class")
    assert list(tmp.iterdir()) == []


@pytest.mark.parametrize("target, message", [
    ("builtins:print", "names a function, not a class"),
    ("os:path", "names a module, not a class"),
    ("math:pi", "names a float, not a class"),
    ("tempfile:TemporaryDirectory", "has no method f(x, p)"),
    ("no_such_module_here:Plant", "cannot import no_such_module_here"),
    ("os:no_such_attribute", "has no attribute 'no_such_attribute'"),
])
def test_python_that_is_not_a_plant_class_is_refused_by_name(tmp_path, monkeypatch,
                                                             target: str, message: str) -> None:
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    path = write(tmp_path, plant_text(python=target))
    with pytest.raises(ValueError, match=re.escape(message)) as exc:
        plantfile.load(path)
    assert str(exc.value).startswith(f"{path}: python")
    assert list((tmp_path / "tmp").iterdir()) == []


CLASSES = '''
import math
import numpy as np


class MathSin:
    def f(self, x, p):
        return -math.sin(x[0])

    def g(self, x, p):
        return 1.0


class Raises:
    def __init__(self):
        raise RuntimeError("no")

    def f(self, x, p):
        return 0.0

    def g(self, x, p):
        return 1.0


class NotCallable:
    f = 1.0
    g = 2.0


class Text:
    def f(self, x, p):
        return "fast"

    def g(self, x, p):
        return 1.0


class WrongShape:
    def f(self, x, p):
        return np.zeros(3)

    def g(self, x, p):
        return 1.0


class SignChange:
    def f(self, x, p):
        return 0.0 * x[0]

    def g(self, x, p):
        return np.cos(3.0 * x[0]) + 0.0 * p["a"]


class Sleeps:
    def f(self, x, p):
        import time
        time.sleep(60)
        return 0.0

    def g(self, x, p):
        return 1.0


class Fine:
    def f(self, x, p):
        return -p["a"] * np.sin(x[0])

    def g(self, x, p):
        return p["b"] + 0.0 * x[0]
'''


@pytest.mark.parametrize("cls, message", [
    ("MathSin", "f(x, p) must take numpy arrays"),
    ("Raises", "RuntimeError: no"),
    ("NotCallable", "has no method f(x, p)"),
    ("Text", "f(x, p) returned str"),
    ("WrongShape", "f(x, p) returned shape (3,)"),
    ("SignChange", "g changes sign or reaches 0 inside the region: g(x1="),
])
def test_a_plant_class_that_cannot_serve_the_tools_is_refused(tmp_path, monkeypatch, cls: str,
                                                               message: str) -> None:
    """A class written with math.sin loads and lists today, and `design` dies in numpy: the
    load calls f and g on floats and on arrays of samples as the tools do."""
    (tmp_path / "hostile_classes.py").write_text(CLASSES)
    monkeypatch.syspath_prepend(str(tmp_path))
    path = write(tmp_path, plant_text(python=f"hostile_classes:{cls}"))
    with pytest.raises(ValueError, match=re.escape(message)) as exc:
        plantfile.load(path)
    assert str(exc.value).startswith(f"{path}: python")
    assert "\n" not in str(exc.value)


def test_a_plant_class_that_hangs_is_stopped_by_name(tmp_path, monkeypatch) -> None:
    from host_sim.plant import python_plant
    monkeypatch.setattr(python_plant, "CLASS_SECONDS", 0.5)
    (tmp_path / "hostile_classes.py").write_text(CLASSES)
    monkeypatch.syspath_prepend(str(tmp_path))
    path = write(tmp_path, plant_text(python="hostile_classes:Sleeps"))
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=re.escape(
            f"{path}: python = 'hostile_classes:Sleeps': the plant class took more than 0.5 s")):
        plantfile.load(path)
    assert time.monotonic() - t0 < 5.0


def test_a_plant_class_of_numpy_functions_loads(tmp_path, monkeypatch) -> None:
    (tmp_path / "hostile_classes.py").write_text(CLASSES)
    monkeypatch.syspath_prepend(str(tmp_path))
    m = plantfile.load(write(tmp_path, plant_text(python="hostile_classes:Fine")))
    assert m.plant().g([0.3]) == 1.0


# 2. expressions that exhaust time, memory or the stack -------------------------------------

ATTACKS = {
    "tower9": "9**9**9",
    "tower10": "10**10**10",
    "state_tower": "x1**(9**9**9)",
    "digits": "1." + "1" * 100_000,
    "megabyte": "x1+" * 333_333 + "1",
    "sum": "+".join(["x1"] * 20_000),
    "minus": "-" * 20_000 + "x1",
    "float_tower": "1e999**0x10**1e308",
    "int_limit": "9**1_000**2",
}


@pytest.mark.parametrize("name", list(ATTACKS))
def test_an_expression_that_exhausts_resources_is_refused_at_once(tmp_path, name: str) -> None:
    path = write(tmp_path, plant_text(f=ATTACKS[name]))
    proc, seconds = cli("plants", str(path))
    assert_refused(proc, path, ": dynamics.f: ")
    assert seconds < 15.0


def test_a_scenario_naming_a_hostile_plant_is_refused(tmp_path) -> None:
    path = write(tmp_path, plant_text(f="9**9**9"), "bad.toml")
    sc = (REPO / "host_sim/plants/designs/cruise_scenario.toml").read_text()
    sc = sc.replace('file = "../cruise.toml"', 'file = "bad.toml"')
    sc = sc.replace("parameters = { m = 1600.0, Cr = 0.01, rho = 1.3, Cd = 0.32, A = 2.4, "
                    "g0 = 9.8 }", "parameters = { a = 2.0 }")
    sc = sc.replace('params = "cruise_params.json"',
                    f'params = "{REPO}/host_sim/plants/designs/cruise_params.json"')
    scenario = write(tmp_path, sc, "sc.toml")
    proc, seconds = cli("run", str(scenario), "--out", str(tmp_path / "out"), "--no-plots",
                        "-q")
    assert_refused(proc, path, ": dynamics.f: ", before=1)  # the runner's "case design: ..."
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*.csv"))
    assert seconds < 15.0


@pytest.mark.parametrize("f, message", [
    ("x1+" * 450 + "1", "has 901 tokens, more than an expression may have (400)"),
    ("x1 " * 700, "characters long, more than an expression may be (2000)"),
    ("(" * 30 + "x1" + ")" * 30, "nested 30 deep, more than an expression may nest (20)"),
    ("x1**" * 25 + "x1", "nested 25 deep, more than an expression may nest (20)"),
    ("1234567890123456789012345678901234567890*x1", "has 40 digits, more than a number may have"),
    ("1e400*x1", "'1e400' is not a finite number"),
    ("0x10*x1", "'0x10': write numbers in decimal"),
    ("2**(3**2)", "a power of numbers"),
    ("x1**(2**70)", "the exponent of a power must be a state, a parameter or a number of"),
    ("x1**(10*10*10)", "the exponent of a power must be a state, a parameter or a number of"),
    ("2**0.5*x1", "a power of numbers needs a whole exponent"),
    ("(2**60)**60", "a power of numbers"),
    ("Max(" + ", ".join(f"x1 + {i}" for i in range(12)) + ")", "Max takes 1 to 8 arguments"),
    ("sqrt", "sqrt is a function"),
    ("pi(1)", "pi is not a function"),
    ("(x1, a)", "is not an expression"),
    ("999999999999999999999999999999**10*999999999999999999999999999999**10*"
     "999999999999999999999999999999**10*999999999999999999999999999999**10*"
     "999999999999999999999999999999**10*999999999999999999999999999999**10", "a number"),
])
def test_expressions_are_bounded_before_sympy_sees_them(tmp_path, f: str, message: str) -> None:
    path = write(tmp_path, plant_text(f=f))
    t0 = time.process_time()
    with pytest.raises(ValueError, match=re.escape(message)) as exc:
        plantfile.load(path)
    assert time.process_time() - t0 < 2.0
    assert str(exc.value).startswith(f"{path}: dynamics.f: ")
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("f", ["x1**(1/3) + 1", "x1**2 - 2**3*x1 + 10**(-3)", "exp(x1)**2",
                               "2**x1", "-x1**-1 + 3", "Min(x1, a) + Max(1, a)",
                               "-(-(-(-x1)))", "log(2 + x1, 10)"])
def test_ordinary_expressions_still_parse(tmp_path, f: str) -> None:
    region = "[0.5, 1.0]"
    text = plant_text(f=f).replace("[-1.0, 1.0]", region)
    m = plantfile.load(write(tmp_path, text))
    assert m.f_expr is not None


def test_a_load_in_another_thread_relies_on_the_static_bounds(tmp_path) -> None:
    path = write(tmp_path, plant_text(f="x1**(2**70)"))
    out: list[BaseException | plantfile.PlantModel] = []

    def work() -> None:
        try:
            out.append(plantfile.load(path))
        except ValueError as exc:
            out.append(exc)

    t = threading.Thread(target=work, daemon=True)
    t.start()
    t.join(20.0)
    assert len(out) == 1 and isinstance(out[0], ValueError), out
    assert "dynamics.f" in str(out[0])
    good = write(tmp_path, plant_text(), "good.toml")
    t = threading.Thread(target=lambda: out.append(plantfile.load(good)), daemon=True)
    t.start()
    t.join(20.0)
    assert isinstance(out[-1], plantfile.PlantModel)


# 3. f and g over the whole region and the parameter ranges ---------------------------------

K1 = PARAMS + 'k = { nominal = 1.0, range = [1.0, 1.0] }\n' \
              'k1 = { nominal = 1.0, range = [0.5, 6.0] }\n'


@pytest.mark.parametrize("f, g, params, words", [
    (None, "1-2*exp(-100*(x1-0.5)**2)", None,
     ["dynamics.g: g changes sign or reaches 0 inside the region: g(x1=", "but g(x1="]),
    (None, "(x1-0.3)**2", None,
     ["dynamics.g: g changes sign or reaches 0 inside the region:", "|g(x1=0.3", "below 1e-06"]),
    (None, "k*cos(k1)", K1,
     ["dynamics.g: g changes sign or reaches 0 inside the region: g(", "k1=", "but g("]),
    ("1/(x1-0.3)", None, None,
     ["dynamics.f: f divides by x1 - 0.3, which changes sign inside the region", "at x1=0."]),
    ("sqrt((x1-0.3)**2-0.01)", None, None,
     ["dynamics.f: f takes sqrt((x1 - 0.3)**2 - 0.01), whose base (x1 - 0.3)**2 - 0.01 is "
      "negative: -0.0", "at x1=0."]),
    ("log(Abs(x1-0.3))", None, None,
     ["dynamics.f: f takes the log of Abs(x1 - 0.3), which", "x1=0.3"]),
    ("tan(2*x1)", None, None, ["dynamics.f: f takes tan(2*x1), whose cos(2*x1)", "x1="]),
])
def test_f_and_g_are_checked_over_the_whole_region(tmp_path, f, g, params, words) -> None:
    path = write(tmp_path, plant_text(f=f, g=g, params=params))
    with pytest.raises(ValueError) as exc:
        plantfile.load(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: dynamics.")
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)
