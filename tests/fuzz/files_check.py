"""The property every shared file must have, for the property tests and the fuzz driver.

A plant file, a scenario or a campaign is loaded as the command a user runs loads it
(`python -m host_sim plants FILE`, `run SCENARIO`, `campaign FILE`, up to where they would
write their output). Then either it is accepted and sane (a plant's f and g finite, g not
zero, at the centre of its region; each case of a scenario one the runner can start: the plant
of the controller's order, x0 and the measurement noise one value per state, the controller's
parameters with the case's overrides accepted by the firmware, 1..MAX_STEPS periods; a
campaign's first draw finite), or it is refused with a ValueError each of whose lines names
the file (or a file it names) and says where. Either way: within CPU_LIMIT seconds, with no
warning or anything else printed, no file created, written or removed anywhere (an audit
hook refuses it, and the example folder, a private temporary folder, the repository's top and
the library's folders are listed before and after), and no child process (the audit hook
refuses it; psutil counts the children).
"""
from __future__ import annotations

import io
import json
import math
import os
import re
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parent))
from files_gen import REPO, Case  # noqa: E402

sys.path.insert(0, str(REPO))
from host_sim.campaign import draws  # noqa: E402
from host_sim.plant import plantfile  # noqa: E402
from host_sim.plant.disturbance import make_disturbance  # noqa: E402
from host_sim.plant.from_scenario import make_plant  # noqa: E402
from host_sim.schemas.scenario import MAX_STEPS, MAX_SUBSTEPS  # noqa: E402
from host_sim.sil import scenario  # noqa: E402
from host_sim.sil.native import firmware_verdict  # noqa: E402
from host_sim.sil.runner import case_params  # noqa: E402

CPU_LIMIT = 2.0     # seconds of CPU per load
WALL_LIMIT = 30.0   # a load still running after this is a hang (the alarm ends it)
LINE_LIMIT = 4000   # characters in one line of a message (paths: at most 1024 each)
WATCHED = [REPO, REPO / "host_sim" / "plants", REPO / "host_sim" / "plants" / "designs",
           REPO / "host_sim" / "scenarios", REPO / "host_sim" / "campaigns", REPO / "tests" / "py",
           REPO / "tests" / "fuzz"]
SPECIAL = ["/dev/zero", "/dev/null", "/proc/self/environ", "/proc/self/mem",
           str(REPO / "host_sim" / "plants")]


# Defects found by this property in code its author may not change, reported to the lead: a
# failure that matches one is counted in KNOWN_SEEN instead of failing. FILES_PROPERTY_STRICT=1
# fails on them too (and an entry whose defect is fixed is to be removed).
KNOWN: dict[str, Callable[[str, str, Case], bool]] = {
    # schemas/common.py describe(): the input (a 4000-digit number, a megabyte string) and
    # pydantic's message ("Input tag '...'") in full in the message
    "common.describe echoes the input": lambda failure, message, case: failure.startswith(
        "a line of ") and ("(got " in failure or "Input tag '" in failure),
    # plant/region_check.py: a region or parameter range near the largest double overflows
    # numpy (0.5 * (lo + hi), hi - lo), and its RuntimeWarnings are printed
    "region_check warns of overflow": lambda failure, message, case: failure.startswith(
        "printed a warning (") and "region_check.py:" in failure.split("):")[0],
    # plant/python_plant.py: python = "module:Class" imports any module, whose top-level
    # code runs: antigravity opens a web browser (a child process), this prints to stdout
    "python imports any module": lambda failure, message, case: any(
        re.search(rb'python = "(antigravity|this):', d) for d in case.files.values()) and (
        failure.startswith(("forbidden: ", "printed "))),
}
KNOWN_SEEN: dict[str, int] = {}
STRICT = os.environ.get("FILES_PROPERTY_STRICT") == "1"


class PropertyFailed(AssertionError):
    """The property does not hold for a case (the message says how)."""


class Forbidden(BaseException):
    """An audit event of a child process or a file written (no `except Exception` hides it)."""


class Hang(BaseException):
    """The wall-clock alarm of a load."""


_WATCH: dict[str, Any] = {"on": False, "events": []}
_PROCESS = {"subprocess.Popen", "os.system", "os.fork", "os.forkpty", "os.posix_spawn",
            "os.spawn", "os.exec", "os.startfile", "pty.spawn", "os.kill", "os.killpg"}
_FILES = {"os.mkdir", "os.rename", "os.remove", "os.rmdir", "os.symlink", "os.link",
          "os.truncate", "shutil.rmtree", "shutil.copyfile", "shutil.move", "os.chmod",
          "os.chown", "tempfile.mkstemp", "tempfile.mkdtemp", "os.utime"}
_WRITES = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC


def _hook(event: str, args: tuple[Any, ...]) -> None:
    if not _WATCH["on"]:
        return
    bad = event in _PROCESS or event in _FILES
    if event == "open" and len(args) >= 3:
        mode, flags = args[1], args[2]
        bad = (isinstance(mode, str) and any(c in mode for c in "wax+")) or \
            (isinstance(flags, int) and bool(flags & _WRITES))
    if bad:
        _WATCH["events"].append(f"{event}{tuple(str(a)[:80] for a in args)}")
        raise Forbidden(f"audit event {event}")


sys.addaudithook(_hook)


def prepare(root: Path) -> None:
    """The example folder's fixtures the paths of the mutations point at."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "dir").mkdir(exist_ok=True)
    for name, target in (("loop.toml", "loop.toml"), ("zero.toml", "/dev/zero")):
        if not os.path.lexists(root / name):
            os.symlink(target, root / name)
    if not os.path.lexists(root / "fifo"):
        os.mkfifo(root / "fifo")


def write(case: Case, root: Path) -> Path:
    """case's files in root (prepared); the path of the file to load."""
    prepare(root)
    for name in list(os.listdir(root)):
        if name not in ("dir", "loop.toml", "zero.toml", "fifo"):
            os.remove(root / name)
    for name, data in case.files.items():
        (root / name).write_bytes(data)
    return root / case.top


def _finite(what: str, v: Any) -> None:
    if not math.isfinite(float(v)):
        raise PropertyFailed(f"accepted, but {what} is not finite: {v!r}")


def sane_plant(m: plantfile.PlantModel) -> str:
    """f and g of an accepted plant at the centre of its region, nominal parameters."""
    if not 1 <= m.order <= 4 or len(m.spec.states) != m.order:
        raise PropertyFailed(f"accepted a plant of order {m.order} with "
                             f"{len(m.spec.states)} states")
    x = [0.5 * s.region[0] + 0.5 * s.region[1] for s in m.spec.states]
    p = m.nominal()
    f, g = float(m.f(x, p)), float(m.g(x, p))
    _finite(f"f at the centre {x}", f)
    _finite(f"g at the centre {x}", g)
    if g == 0.0:
        raise PropertyFailed(f"accepted, but g is 0 at the centre {x}")
    sim = m.plant()
    _finite("the simulation's f", sim.f(x))
    return f"plant {m.name}, order {m.order}"


def sane_case(sc: scenario.Scenario, case: scenario.Case, params: dict[str, Any],
              order: int) -> None:
    """What run_case does before its first period, for one case of an accepted scenario (a
    ValueError here is one the load should have given)."""
    p = case_params(sc, case, params)
    verdict = firmware_verdict(json.dumps(p).encode())
    if verdict is not None:
        raise PropertyFailed(f"accepted, but the firmware rejects case {case.name}: {verdict}")
    ts = float(p["ts_s"])
    steps = round(sc.duration_s / ts)
    if not 1 <= steps <= MAX_STEPS or not 1 <= sc.substeps <= MAX_SUBSTEPS:
        raise PropertyFailed(f"accepted {steps} steps of {ts} s, {sc.substeps} substeps")
    if not 0 <= sc.transient_s < sc.duration_s:
        raise PropertyFailed(f"accepted transient_s {sc.transient_s} of {sc.duration_s}")
    if p["order"] != order:
        raise PropertyFailed(f"accepted a plant of order {order} for a controller of "
                             f"order {p['order']}")
    x0 = [float(v) for v in sc.plant.get("x0", [0.0] * order)]
    if len(x0) != order:
        raise PropertyFailed(f"accepted x0 = {x0} for a plant of order {order}")
    make_disturbance(sc.disturbance, case.pulses).measured(x0)


def _cases(sc: scenario.Scenario, cases: list[scenario.Case], params: dict[str, Any],
           order: int) -> None:
    for case in cases:
        try:
            sane_case(sc, case, params, order)
        except ValueError as exc:
            raise PropertyFailed(f"accepted, but case {case.name} cannot start: {exc}") from None


def load_plant(path: Path) -> str:
    """`plants FILE`."""
    return sane_plant(plantfile.find(str(path)))


def load_scenario(path: Path) -> str:
    """`run SCENARIO`, up to its first period. The plant is made as run_case makes it: a
    ValueError there is the plant file's refusal (or of the scenario's values for it)."""
    sc = scenario.load(path)
    params = sc.params()
    plant, _ = make_plant(sc.plant, sc.path)
    _cases(sc, sc.cases, params, plant.order)
    return f"scenario {sc.name}, {len(sc.cases)} cases"


def load_campaign(path: Path) -> str:
    """`campaign FILE`, up to its first draw."""
    c = draws.load(path)
    sc, case, model, params = draws.setup(c)
    _cases(sc, [case], params, model.order)
    base = [float(v) for v in sc.plant.get("x0", [0.0] * model.order)]
    d = draws.sample(c, model, base, 0)
    for k, v in [*d["values"].items(), *enumerate(d["x0"]), ("scale", d["scale"])]:
        _finite(f"draw 0's {k}", v)
    draws.physical(model, [d["values"]])
    return f"campaign {c['name']}, {c['runs']} runs"


def warm_up(root: Path) -> None:
    """One load of each kind outside the property: the modules the loaders import lazily
    (and their byte code, which the property would see written) are loaded before it runs."""
    import random

    from files_gen import RandomDraw, gen_case
    draw = RandomDraw(random.Random(0))
    for kind, load in LOADERS.items():
        try:
            load(write(gen_case(draw, kind, mutate=False), root))
        except (ValueError, PropertyFailed):
            pass  # the property says so when it loads the kind


LOADERS: dict[str, Callable[[Path], str]] = {"plant": load_plant, "scenario": load_scenario,
                                             "campaign": load_campaign}


def _listing(folders: list[Path]) -> dict[str, list[str]]:
    return {str(f): sorted(os.listdir(f)) if f.is_dir() else [] for f in folders}


def _children() -> set[int]:
    return {c.pid for c in psutil.Process().children(recursive=True)}


@contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def on_alarm(signum: int, frame: Any) -> None:
        raise Hang()

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Outcome:
    """What a load did: accepted (what), or the message; and its CPU seconds."""

    accepted: bool
    text: str
    cpu: float


def _message_ok(msg: str, root: Path) -> str | None:
    """Why the message of a refusal breaks the property, or None."""
    lines = msg.splitlines() or [""]
    for line in lines:
        if len(line) > LINE_LIMIT:
            return f"a line of {len(line)} characters: {line[:300]}..."
        if not any(s in line for s in [str(root), *SPECIAL]) or ": " not in line:
            return f"a line that names no file: {line[:300]!r}"
    return None


def check(case: Case, root: Path) -> Outcome:
    """Load case (written in root) as its command would; PropertyFailed if the property does
    not hold. The temporary folder is private to root while it runs."""
    path = write(case, root)
    private = root.parent / (root.name + ".tmp")
    private.mkdir(exist_ok=True)
    watched = [root, private, *WATCHED]
    before, kids = _listing(watched), _children()
    old_tmp, old_env = tempfile.tempdir, os.environ.get("TMPDIR")
    tempfile.tempdir, os.environ["TMPDIR"] = str(private), str(private)
    accepted, text, failure = False, "", None
    t0 = time.process_time()
    printed = io.StringIO()
    caught: list[str] = []

    def shown(message: Any, category: type, filename: str, lineno: int, *rest: Any) -> None:
        frames = [f for f in traceback.extract_stack()[:-1] if "host_sim" in f.filename]
        where = f"{Path(filename).name}:{lineno}" + (
            f" from {Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else "")
        caught.append(f"({where}): {category.__name__}: {message}")

    try:
        with warnings.catch_warnings(), _alarm(WALL_LIMIT), redirect_stdout(printed), \
                redirect_stderr(printed):
            warnings.simplefilter("always")
            warnings.showwarning = shown
            _WATCH["on"], _WATCH["events"] = True, []
            try:
                text = LOADERS[case.kind](path)
                accepted = True
            except ValueError as exc:
                text = str(exc)
            finally:
                _WATCH["on"] = False
        if printed.getvalue():  # the CLI would show it beside its own line
            failure = f"printed {printed.getvalue()[:300]!r}"
        if caught:
            failure = f"printed a warning {caught[0]}"
    except PropertyFailed as exc:
        failure = str(exc)
    except Forbidden:
        failure = f"forbidden: {'; '.join(_WATCH['events'])}"
    except Hang:
        failure = f"still running after {WALL_LIMIT:g} s"
    except RecursionError:  # a BaseException's subclass would show as a traceback to a user
        failure = "RecursionError"
    except Exception as exc:  # noqa: BLE001 - what the property forbids
        failure = f"{type(exc).__name__}: {str(exc)[:500]}"
    finally:
        cpu = time.process_time() - t0
        tempfile.tempdir = old_tmp
        if old_env is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = old_env
    if failure is None and cpu > CPU_LIMIT:
        failure = f"took {cpu:.2f} s of CPU"
    after = _listing(watched)
    if failure is None and after != before:
        new = {k: sorted(set(after[k]) ^ set(before[k])) for k in after if after[k] != before[k]}
        failure = f"changed folders: {new}"
    if failure is None and _children() - kids:
        failure = f"left child processes {sorted(_children() - kids)}"
    if failure is None and not accepted:
        failure = _message_ok(text, root)
    known = None if failure is None or STRICT else \
        next((k for k, match in KNOWN.items() if match(failure, text, case)), None)
    if known is not None:
        KNOWN_SEEN[known] = KNOWN_SEEN.get(known, 0) + 1
        return Outcome(False, f"known defect: {known}", cpu)
    if failure is not None:
        raise PropertyFailed(f"{case.kind} {case.top} ({'; '.join(case.note) or 'unmutated'})"
                             f": {failure}" + ("" if accepted else f"\nmessage: {text[:500]}"))
    return Outcome(accepted, text, cpu)
