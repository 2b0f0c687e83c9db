"""Plant files, scenarios and campaigns for the property tests and the fuzz driver: valid ones
built as dicts from the schemas (and the library's files), rendered as TOML, then mutated as a
hostile user would (keys dropped, duplicated, retyped; numbers at their extremes; expressions
bent; paths pointed at a directory, a device, a FIFO or nothing; the TOML itself broken).

Every choice goes through a Draw, so hypothesis (which shrinks) and a plain random.Random (the
fuzz driver, which runs for a time budget) generate the same inputs.
"""
from __future__ import annotations

import copy
import datetime as dt
import json
import math
import random
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TypeVar

REPO = Path(__file__).resolve().parents[2]
PLANTS = REPO / "host_sim" / "plants"
DESIGNS = PLANTS / "designs"
T = TypeVar("T")


class Draw(Protocol):
    """The source of every choice (hypothesis's data.draw or a random.Random)."""

    def choice(self, options: Sequence[T]) -> T: ...

    def integer(self, lo: int, hi: int) -> int: ...


class RandomDraw:
    """A Draw from random.Random (the fuzz driver's)."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng

    def choice(self, options: Sequence[T]) -> T:
        return options[self.rng.randrange(len(options))]

    def integer(self, lo: int, hi: int) -> int:
        return self.rng.randint(lo, hi)


# ---- TOML out ------------------------------------------------------------------------------

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k, ensure_ascii=False)


def value(v: Any) -> str:
    """v as a TOML value (inline tables and arrays for containers)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, dt.date, dt.time)):
        return v.isoformat() if isinstance(v, (dt.date, dt.time)) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {value(x)}" for k, x in v.items()) + " }"
    return "[" + ", ".join(value(x) for x in v) + "]"


def render(doc: dict[str, Any]) -> str:
    """A document as TOML: scalars and arrays first, then [tables] and [[arrays of tables]]."""
    def tables(v: Any) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)

    lines = [f"{_key(k)} = {value(v)}" for k, v in doc.items()
             if not isinstance(v, dict) and not (tables(v) and k == "cases")]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += [f"\n[{_key(k)}]"] + [f"{_key(a)} = {value(b)}" for a, b in v.items()]
        elif tables(v) and k == "cases":
            for item in v:
                lines += [f"\n[[{_key(k)}]]"] + [f"{_key(a)} = {value(b)}" for a, b in item.items()]
    return "\n".join(lines) + "\n"


# ---- valid documents -----------------------------------------------------------------------

LIBRARY = {p.stem: tomllib.loads(p.read_text()) for p in sorted(PLANTS.glob("*.toml"))}
SCENARIOS = {p.stem: tomllib.loads(p.read_text()) for p in sorted(DESIGNS.glob("*_scenario.toml"))}
CAMPAIGNS = {p.stem: tomllib.loads(p.read_text())
             for p in sorted((REPO / "host_sim" / "campaigns").glob("*.toml"))}
PARAMS_BY_ORDER = {json.loads(p.read_text())["order"]: p for p in sorted(DESIGNS.glob("*.json"))}
PARAM_NAMES = ["m", "b", "c", "k", "a0", "a1", "mu", "J", "R", "tau"]
TERMS = ["x{i}", "x{i}**2", "x{i}**3", "sin(x{i})", "cos(x{i})", "tanh(x{i})", "x{i}*Abs(x{i})",
         "exp(-x{i}**2)", "atan(x{i})", "Min(x{i}, 1)"]


def gen_plant(d: Draw) -> dict[str, Any]:
    """A plant file the schema and the region check accept: bounded terms in f, g > 0."""
    n = d.integer(1, 4)
    states = []
    for i in range(n):
        lo = d.choice([-10.0, -1.0, -0.75, 0.0, 0.1, 10.0])
        states.append({"name": f"s{i + 1}", "unit": d.choice(["m", "", "rad/s"]),
                       "region": [lo, lo + d.choice([0.5, 1.0, 2.0, 30.0])]})
    params: dict[str, Any] = {}
    count = d.choice([1, 2, 3, 4, 16])
    for name in (PARAM_NAMES + [f"p{i}" for i in range(16)])[:count]:
        lo = d.choice([0.5, 1.0, 1e-3, 100.0])
        hi = lo * d.choice([1.0, 2.0, 4.0])
        params[name] = {"nominal": d.choice([lo, hi, 0.5 * (lo + hi)]), "range": [lo, hi]}
    names = list(params)
    terms = []
    for _ in range(d.choice([1, 2, 3, 4, 24])):
        t = d.choice(TERMS).format(i=d.integer(1, n))
        terms.append(f"{d.choice(['-1', '0.5', '-2.5', '3'])}*{d.choice(names)}*{t}")
    p = d.choice(names)
    g = d.choice(["{p}", "1.0", "{p}*(2 + sin(x1))", "1/{p}", "{p} + x1**2"]).format(p=p)
    doc: dict[str, Any] = {"name": f"gen{n}", "source": "generated", "order": n,
                           "states": states, "dynamics": {"f": " + ".join(terms), "g": g},
                           "parameters": params,
                           "target": {"text": "t", "rms_e_max": d.choice([1e-3, 1.0])}}
    if d.integer(0, 1):
        doc["input"] = {"name": "u", "unit": "N", "range": [-1.0, d.choice([1.0, 10.0])],
                        "slew_per_s": 100.0}
    if d.integer(0, 1):
        doc["design"] = {"train_at": {p: params[p]["nominal"]}, "k_s": 5.0, "u_max": 10.0}
    return doc


def plant_doc(d: Draw) -> dict[str, Any]:
    """A library plant file or a generated one."""
    return copy.deepcopy(LIBRARY[d.choice(sorted(LIBRARY))]) if d.integer(0, 1) \
        else gen_plant(d)


def gen_scenario(d: Draw, plant: dict[str, Any] | None, ts: float) -> dict[str, Any]:
    """A scenario of the plant (None: a built-in model, order 2) at the period ts."""
    n = int(plant["order"]) if plant else 2
    duration = d.choice([0.01, 0.2, 1.0, 20.0])
    if plant is None:
        spec: dict[str, Any] = d.choice([{"model": "msd", "m": 0.1, "b": 0.5, "k0": 0.05,
                                          "k1": 5.0}, {"model": "linear", "a": [1.0, 2.0],
                                                       "b": 1.0}])
        x0 = [0.0] * n
    else:
        pars = plant.get("parameters", {})
        chosen = [k for k in pars if d.integer(0, 1)]
        spec = {"model": "file", "file": "plant.toml",
                "parameters": {k: pars[k]["range"][d.integer(0, 1)] for k in chosen}}
        x0 = [float(s["region"][0]) for s in plant["states"]]
    if d.integer(0, 1):
        spec["x0"] = x0
    sines = d.integer(0, 2)
    ref = {"amplitude": [d.choice([0.0, 0.1, 2.0])] * sines,
           "omega_rad_s": [d.choice([0.1, 1.0, 3.0])] * sines,
           "phase_rad": [0.0] * sines, "offset": d.choice([0.0, 0.5])}
    doc: dict[str, Any] = {"name": "gen", "duration_s": duration, "substeps": d.integer(1, 8),
                           "transient_s": duration * d.choice([0.0, 0.5]), "params": "params.json",
                           "plant": spec, "reference": ref}
    if d.integer(0, 1):
        doc["disturbance"] = {"bias": 0.001, "sine_amplitude": [0.001], "sine_omega_rad_s": [7.0],
                              "sine_phase_rad": [0.0], "noise": 0.001, "seed": d.integer(0, 9),
                              "pulses": [{"start_s": 0.0, "end_s": duration, "amplitude": 1.0}],
                              "measurement_noise": [1e-4] * n}
    cases = []
    for i in range(d.integer(1, 3)):
        case: dict[str, Any] = {"name": f"c{i}", "adapt": bool(d.integer(0, 1))}
        if d.integer(0, 1):
            case["overrides"] = d.choice([{"k_s": 5.0}, {"switching_mode": "paper"},
                                          {"ts_s": ts}, {"actuator.u_max": 5.0}])
        if d.integer(0, 1):
            case["pulses"] = [{"start_s": 0.5 * duration, "end_s": duration, "amplitude": 2.0,
                               "rise_s": 0.0}]
        cases.append(case)
    doc["cases"] = cases
    return doc


def gen_campaign(d: Draw, scenario: dict[str, Any], order: int) -> dict[str, Any]:
    """A campaign of the scenario (whose plant is a file of the given order)."""
    doc: dict[str, Any] = {"name": "gen", "scenario": "scenario.toml",
                           "case": d.choice([c["name"] for c in scenario["cases"]]),
                           "runs": d.choice([1, 10, 1000]), "seed": d.integer(0, 5),
                           "worst": d.integer(0, 5)}
    if d.integer(0, 1):
        doc["duration_s"] = scenario["duration_s"]
    if d.integer(0, 1):
        doc["params"] = "params.json"
    doc["sampling"] = {"stress": d.choice([1.0, 1.2, 3.0]), "x0_spread": [0.01] * order,
                       "disturbance_scale": [0.0, 1.0], "reference_scale": [0.5, 1.0]}
    if d.integer(0, 1):
        doc["sampling"]["measurement_noise"] = [1e-4] * order
    doc["criteria"] = {"s_factor": 1.0, "max_limited_share": 0.05}
    return doc


# ---- mutations -----------------------------------------------------------------------------

EXTREMES: list[Any] = [0, 0.0, -0.0, 1e308, -1e308, 1.7976931348623157e308, 1e-308, 5e-324,
                       -1, -1.0, -1e-9, 2**63, -(2**63) - 1, 10**30, 10**4000, math.nan, math.inf,
                       -math.inf, "nan", "1.0", "", True, [], {}, [1.0], dt.date(1979, 5, 27),
                       dt.datetime(1979, 5, 27, 7, 32), dt.time(7, 32), 1e37, 3.5e38, 1e-6]
PATHS = [".", "", "dir", "/dev/zero", "/dev/null", "fifo", "missing.toml", "loop.toml",
         "zero.toml", "/", "/proc/self/environ", "/proc/self/mem", "a" * 300 + ".toml",
         "a" * 300, "p\x00.toml", "../" * 40 + "x.toml", "msd", "cruise", "nope", "plant.toml",
         "scenario.toml", "campaign.toml", "params.json", "~/x.toml", "dir/../plant.toml"]
PYTHON = ["os:path", "builtins:print", "math:pi", "no_such_module_here:P", "os:getcwd",
          "tempfile:TemporaryDirectory", "collections:OrderedDict", "fractions:Fraction",
          "host_sim.plant.dynamics:PhaseVariablePlant", "json:JSONDecoder", "x:y:z", "os",
          "antigravity:Plant", "this:Plant"]
EXPRESSIONS = ["9**9**9", "x1**(2**70)", "1e308*x1*x1", "1/x1", "1/(x1 - x1)", "log(x1)",
               "sqrt(-1 - x1**2)", "tan(x1)", "exp(exp(exp(x1)))", "x1**x1", "y", "x9",
               "__import__('os')", "os.system", "lambda: 1", "x1.real", "x1[0]", "0x10",
               "1e999", "nan", "zoo", "I", "oo", "Symbol('z')", "Integer(7)", "sign(x1)",
               "Max(" + ", ".join(["x1"] * 9) + ")", "(" * 25 + "x1" + ")" * 25,
               "+".join(["x1"] * 500), "-" * 300 + "x1", "sin", "pi", "1/0", "0**-1",
               "Abs(x1)**0.5", "log(0)", "x1**1e10", "(1e308*1e308)*x1", "1." + "1" * 40]


def _slots(node: Any, out: list[tuple[Any, Any]]) -> list[tuple[Any, Any]]:
    """Every (container, key) of a document, depth first."""
    items = node.items() if isinstance(node, dict) else enumerate(node) \
        if isinstance(node, list) else []
    for k, v in list(items):
        out.append((node, k))
        _slots(v, out)
    return out


def _expression(d: Draw, text: str) -> str:
    """An expression bent: an operator swapped, a hostile part spliced in, or nested."""
    how = d.integer(0, 4)
    if how == 0 and any(c in text for c in "+-*/"):
        ops = [i for i, c in enumerate(text) if c in "+-*/"]
        i = d.choice(ops)
        return text[:i] + d.choice(["+", "-", "*", "/", "**", "//", "%", "@", "<", "=="]) + \
            text[i + 1:]
    if how == 1:
        return d.choice(EXPRESSIONS)
    if how == 2:
        return f"{text} {d.choice(['+', '*', '/', '**'])} {d.choice(EXPRESSIONS)}"
    if how == 3:
        k = d.choice([5, 19, 20, 21, 60])
        return d.choice(["sin(", "(", "-(", "exp(", "1/("]) * k + text + ")" * k
    return " + ".join([text] * d.choice([2, 50, 200]))


def mutate_doc(d: Draw, doc: dict[str, Any], note: list[str]) -> dict[str, Any]:
    """doc with one change to one of its keys or values."""
    doc = copy.deepcopy(doc)
    slots = _slots(doc, [])
    if not slots:
        return doc
    box, k = d.choice(slots)
    old = box[k]
    kinds = ["drop", "copy", "retype", "extreme", "path", "python", "grow"]
    how = d.choice(kinds + ["expression"] * 2 if isinstance(old, str) else kinds)
    if how == "drop":
        del box[k]
    elif how == "copy" and isinstance(box, dict):
        new = d.choice([k + "_", k.upper(), k[:-1] or "x", "x" + k, "comment", "k1", "kl"])
        box[new] = copy.deepcopy(old)
        how += f" as {new!r}"
    elif how == "copy":
        box.append(copy.deepcopy(old))
    elif how == "retype":
        box[k] = d.choice([str(old), [old], {"v": old}, True, 1, 1.5])
    elif how == "extreme":
        box[k] = d.choice(EXTREMES)
    elif how == "expression":
        box[k] = _expression(d, old)
    elif how == "path":
        box[k] = d.choice(PATHS)
    elif how == "python":  # a plant class instead of (or beside) the expressions
        k, box = "python", doc
        doc["python"] = d.choice(PYTHON)
        if d.integer(0, 1):
            doc.pop("dynamics", None)
    elif isinstance(old, str):  # grow
        box[k] = old * min(d.choice([2, 1000, 100_000]), (1 << 20) // max(len(old), 1) + 1)
    else:
        box[k] = [copy.deepcopy(old)] * d.choice([5, 17, 100])
    shown = short(box[k]) if how != "drop" and not how.startswith("copy") else ""
    note.append(f"{how} at {k!r}" + (f": {shown}" if shown else ""))
    return doc


DEEP = ["x = " + "[" * 63 + "]" * 63, "x = " + "[" * 65 + "]" * 65, "x = " + "[" * 5000,
        "x = " + "{ a = " * 2000 + "1" + " }" * 2000, "a." * 60 + "a = 1", "a." * 3000 + "a = 1",
        "[" + "a." * 3000 + "a]", "reference.amplitude." + "a." * 1200 + "a = 1",
        "x = " + "9" * 5000, "x = 0." + "1" * 5000, "x = 1e" + "9" * 400]
BREAK = ["[", "]", "{", "}", "=", '"', "'", "\n", "#", "\\", '"""', "[[cases]]", "\ufeff",
         "\x00", "\t", "\r\n", "é", "\u202e", "= =", "[plant]", "[plant]\n[plant]"]


def mutate_text(d: Draw, text: str, note: list[str]) -> bytes:
    """text broken as TOML (or as UTF-8), or prefixed with something nested without end."""
    data = text
    how = d.integer(0, 7)
    lines = data.splitlines(keepends=True)
    keyed = [i for i, line in enumerate(lines) if re.match(r"^[A-Za-z_]\w* = ", line)]
    if how == 0:
        at = d.integer(0, len(data))
        data = data[:at] + d.choice(BREAK) + data[at:]
    elif how == 1 and data:
        at = d.integer(0, len(data) - 1)
        data = data[:at] + data[at + d.integer(1, 8):]
    elif how == 2 and lines:
        i = d.integer(0, len(lines) - 1)
        lines.insert(i, lines[i])
        data = "".join(lines)
    elif how == 3:
        data = d.choice(DEEP) + "\n" + data
    elif how == 4:
        data = data[: d.integer(0, len(data))]
    elif how == 5:
        note.append("bytes")
        raw = bytearray(data.encode())
        raw.insert(d.integer(0, len(raw)), d.choice([0xFF, 0xC3, 0x80, 0xED, 0x00]))
        return bytes(raw)
    elif how == 6 or not keyed:
        data = data.replace("\n", d.choice(["\r\n", "\r", "\n\n", " \\\n"]))
    else:  # a value made a table nested by a dotted key (which no bracket counts)
        i = d.choice(keyed)
        key = lines[i].split(" = ", 1)[0]
        lines[i] = f"{key}.{'a.' * d.choice([60, 1200, 5000])}a = 1\n"
        data = "".join(lines)
    note.append(f"text {how}")
    return data.encode("utf-8", "surrogatepass")


def short(v: Any, n: int = 60) -> str:
    """repr(v), at most n characters (for the notes of a case)."""
    r = repr(v)
    return r if len(r) <= n else r[: n - 3] + "..."


@dataclass
class Case:
    """One input: its files (name -> bytes) in an example folder and the one to load."""

    kind: str
    top: str
    files: dict[str, bytes] = field(default_factory=dict)
    note: list[str] = field(default_factory=list)


def _scenario_doc(d: Draw, plant: dict[str, Any] | None, ts: float) -> dict[str, Any]:
    """The library's design scenario of a library plant (paths made local), or a new one."""
    lib = SCENARIOS.get(f"{plant.get('name')}_scenario") if plant else None
    if lib is None or d.integer(0, 1):
        return gen_scenario(d, plant, ts)
    doc = copy.deepcopy(lib)
    doc["params"], doc["plant"]["file"] = "params.json", "plant.toml"
    return doc


def gen_case(d: Draw, kind: str, mutate: bool = True) -> Case:
    """A case of kind plant, scenario or campaign: valid files, then (mutate) mostly
    mutated."""
    plant = plant_doc(d)
    order = int(plant["order"])
    params = PARAMS_BY_ORDER[order]
    ts = float(json.loads(params.read_text())["ts_s"])
    docs: dict[str, dict[str, Any]] = {"plant.toml": plant}
    if kind != "plant":
        builtin = kind == "scenario" and order == 2 and d.integer(0, 3) == 0
        scen = _scenario_doc(d, None if builtin else plant, ts)
        if builtin:
            del docs["plant.toml"]
        docs["scenario.toml"] = scen
        if kind == "campaign":
            docs["campaign.toml"] = gen_campaign(d, scen, order)
    top = f"{kind}.toml"
    case = Case(kind, top)
    for name, doc in docs.items():
        edits = 0 if not mutate else d.choice([0, 1, 1, 2, 3]) if name == top \
            else d.choice([0] * 7 + [1])
        for _ in range(edits):
            doc = mutate_doc(d, doc, case.note)
        text = render(doc)
        case.files[name] = mutate_text(d, text, case.note) if mutate and d.integer(0, 5) == 0 \
            else text.encode()
    case.files["params.json"] = params.read_bytes()
    return case
