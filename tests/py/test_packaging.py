"""pyproject.toml says what host_sim needs: every third-party module host_sim imports comes from
a distribution its dependencies name (so `pip install .` brings every feature), each range holds
the version requirements.txt pins (the one tested), and the console script is the guarded
entry point of python -m host_sim."""
from __future__ import annotations

import ast
import importlib
import importlib.metadata as md
import re
import sys
import tomllib
from functools import cache

from packaging.requirements import Requirement

from conftest import REPO

PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())


def _norm(name: str) -> str:
    """A distribution's name as PEP 503 compares them."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirements(extras: bool) -> list[Requirement]:
    project = PYPROJECT["project"]
    out = [Requirement(r) for r in project["dependencies"]]
    if extras:
        out += [Requirement(r) for group in project.get("optional-dependencies", {}).values()
                for r in group]
    return out


def third_party_imports() -> dict[str, str]:
    """Each top-level module host_sim's code imports that is neither the standard library's
    nor host_sim's, with one file that imports it."""
    out: dict[str, str] = {}
    for f in sorted((REPO / "host_sim").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.partition(".")[0]
                if top not in sys.stdlib_module_names and top != "host_sim":
                    out.setdefault(top, str(f.relative_to(REPO)))
    return out


@cache
def _installed_files() -> dict[str, set[str]]:
    """Top-level module names by the installed distribution whose files provide them (for a
    lone extension module, as siphash24's, which packages_distributions() does not see)."""
    out: dict[str, set[str]] = {}
    for dist in md.distributions():
        tops = {str(f).split("/")[0].split(".")[0] for f in dist.files or ()}
        out[_norm(dist.metadata["Name"])] = tops
    return out


def distributions_of(module: str) -> set[str]:
    """The installed distributions that provide a top-level module."""
    found = {_norm(d) for d in md.packages_distributions().get(module, [])}
    return found or {d for d, tops in _installed_files().items() if module in tops}


def test_the_scan_finds_the_imports_it_should() -> None:
    """The scan itself: modules imported at the top and inside functions alike."""
    found = third_party_imports()
    assert {"numpy", "can", "elftools", "pyxcp", "siphash24", "bokeh"} <= set(found)
    assert "json" not in found and "host_sim" not in found


def test_every_third_party_import_comes_from_a_dependency() -> None:
    declared = {_norm(r.name) for r in _requirements(extras=False)}
    missing = []
    for module, where in sorted(third_party_imports().items()):
        dists = distributions_of(module)
        assert dists, f"{module} (imported in {where}) is not installed in this venv"
        if not dists & declared:
            missing.append(f"{module} ({where}): add {' or '.join(sorted(dists))}")
    assert not missing, "pyproject.toml's dependencies lack: " + "; ".join(missing)


def test_each_pin_lies_in_its_range() -> None:
    pins = {}
    for line in (REPO / "requirements.txt").read_text().splitlines():
        line = line.partition("#")[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins[_norm(name)] = version.strip()
    wrong = []
    for r in _requirements(extras=True):
        pin = pins.get(_norm(r.name))
        if pin is None:
            wrong.append(f"{r.name}: not pinned in requirements.txt")
        elif not r.specifier.contains(pin, prereleases=True):
            wrong.append(f"{r.name}: the pin {pin} is outside {r.specifier}")
    assert not wrong, wrong


def test_the_console_script_is_the_guarded_entry() -> None:
    target = PYPROJECT["project"]["scripts"]["host-sim"]
    module, _, attr = target.partition(":")
    assert (module, attr) == ("host_sim.__main__", "entry")
    assert callable(getattr(importlib.import_module(module), attr))
