"""The layout holds: host_sim's import arrows run one way (no module imports one that imports
it back, no room imports a room above it), and modules stay small enough to read at one
sitting (Python about 400 lines, C about 600, unless the file says at its top why not)."""
from __future__ import annotations

import ast
import re
from collections.abc import Iterable
from pathlib import Path

import host_sim
from conftest import REPO

# The rooms of host_sim, lowest first: a room imports only from rooms before it (or itself).
# host_sim/__init__.py lists them in this order too.
LAYERS = ("support", "schemas", "plant", "sil", "report", "design", "bus", "xcp", "monitor",
          "campaign", "paper", "bench", "cli")
PY_LINES, C_LINES = 400, 600
REASON = re.compile(r"longer than (about )?\d+ lines because", re.IGNORECASE)


def module_name(root: Path, path: Path) -> str:
    """host_sim/sil/runner.py -> host_sim.sil.runner; a package's __init__ is the package."""
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(root: Path, path: Path, modules: set[str]) -> set[str]:
    """The modules of the package at root that path imports, wherever in the file (function
    bodies and TYPE_CHECKING blocks too): `from a.b import c` is a.b.c when that is a module,
    else a.b."""
    me = module_name(root, path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                     for a in node.names]
        else:
            continue
        for name in names:
            while name and name not in modules:  # a.b.c.name -> the module a.b.c
                name = name.rpartition(".")[0]
            if name and name != me:
                found.add(name)
    return found


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports, for every .py under root."""
    files = sorted(root.rglob("*.py"))
    modules = {module_name(root, p) for p in files}
    return {module_name(root, p): imports_of(root, p, modules) for p in files}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected group of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def room(module: str) -> str | None:
    """The subpackage a module of host_sim lives in (None for host_sim itself)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] not in ("__main__",) else None


def arrows_up(graph: dict[str, set[str]], layers: Iterable[str]) -> list[str]:
    """Imports from a room to a room above it, as 'a -> b (room x imports room y)'."""
    rank = {name: i for i, name in enumerate(layers)}
    bad = []
    for a, targets in sorted(graph.items()):
        ra = room(a)
        for b in sorted(targets):
            rb = room(b)
            if ra is None or rb is None or ra == rb:
                continue
            if rank[rb] > rank[ra]:
                bad.append(f"{a} -> {b} ({ra} imports {rb}, which sits above it)")
    return bad


HOST_SIM = Path(host_sim.__file__).resolve().parent


def test_no_import_cycle_in_host_sim() -> None:
    found = cycles(import_graph(HOST_SIM))
    assert not found, f"modules that import each other: {found}"


def test_the_cycle_check_finds_a_cycle(tmp_path) -> None:
    """The check itself: two modules of a package that import each other, one through a
    function-level relative import, and a third that only imports; one cycle is found."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("from pkg.sub.b import thing\n")
    (pkg / "sub" / "b.py").write_text("def thing():\n    from . import a\n    return a\n")
    (pkg / "c.py").write_text("import pkg.sub.a\n")
    graph = import_graph(pkg)
    assert graph["pkg.sub.b"] == {"pkg.sub.a"} and graph["pkg.c"] == {"pkg.sub.a"}
    assert cycles(graph) == [["pkg.sub.a", "pkg.sub.b"]]


def test_rooms_import_only_from_rooms_below() -> None:
    graph = import_graph(HOST_SIM)
    rooms = {r for m in graph if (r := room(m)) is not None}
    assert rooms <= set(LAYERS), f"rooms not placed in LAYERS: {sorted(rooms - set(LAYERS))}"
    assert not arrows_up(graph, LAYERS)


def test_an_arrow_up_is_found() -> None:
    graph = {"host_sim.sil.runner": {"host_sim.report.plots"}, "host_sim.report.plots": set()}
    assert arrows_up(graph, LAYERS) == [
        "host_sim.sil.runner -> host_sim.report.plots (sil imports report, which sits above it)"]


def test_the_package_docstring_lists_the_rooms_in_order() -> None:
    listed = [m.group(1) for m in re.finditer(r"^    (\w+) ", host_sim.__doc__ or "", re.M)]
    assert listed == list(LAYERS)


def _too_long(paths: Iterable[Path], limit: int) -> list[str]:
    out = []
    for p in paths:
        text = p.read_text(encoding="utf-8", errors="replace")
        lines = text.count("\n")
        head = "\n".join(text.splitlines()[:15])
        if lines > limit and not REASON.search(head):
            out.append(f"{p.relative_to(REPO)}: {lines} lines")
    return out


def test_python_modules_are_short() -> None:
    py = [p for d in ("host_sim", "tools", "tests") for p in (REPO / d).rglob("*.py")
          if ".venv" not in p.parts]
    assert not _too_long(py, PY_LINES), \
        f"over {PY_LINES} lines without a reason at the top (split it, or say why)"


def test_c_files_are_short() -> None:
    c = [p for d in ("firmware", "hal", "config", "tools", "tests") for ext in ("*.c", "*.h")
         for p in (REPO / d).rglob(ext) if "corpus" not in p.parts]
    assert not _too_long(c, C_LINES), \
        f"over {C_LINES} lines without a reason at the top (split it, or say why)"


def test_the_layout_page_names_every_module() -> None:
    """docs/layout.md's table of host_sim's rooms names exactly the modules each room holds,
    so the map a newcomer reads is the code."""
    rows = re.findall(r"^\| `host_sim/(\w+)/` \|(.*)\|\s*$",
                      (REPO / "docs" / "layout.md").read_text(), re.M)
    named = {r: set(re.findall(r"`(\w+\.py)`", text)) for r, text in rows if r in LAYERS}
    assert set(named) == set(LAYERS), "a row per room"
    for r, files in named.items():
        have = {p.name for p in (HOST_SIM / r).glob("*.py")} - {"__init__.py"}
        assert files == have, (r, "named but missing:", sorted(files - have),
                               "not named:", sorted(have - files))
