"""`python -m host_sim` and the `host-sim` console script: the command line (host_sim/cli/),
behind a guard that turns a missing third-party module (python run outside the venv, a
partial install) into one line that says what to do, exit status 2."""
from __future__ import annotations

import sys

# import name -> the distribution pip installs it from, where the two differ
DISTRIBUTIONS = {"can": "python-can", "yaml": "PyYAML", "elftools": "pyelftools",
                 "pya2l": "pya2ldb", "dateutil": "python-dateutil"}


def missing_module(exc: ModuleNotFoundError) -> str | None:
    """The one-line error for a third-party module that could not be imported, or None when
    the module is host_sim's own (a bug, which keeps its traceback)."""
    name = (exc.name or "").partition(".")[0]
    if not name or name == "host_sim":
        return None
    dist = DISTRIBUTIONS.get(name, name)
    also = f" (package {dist})" if dist != name else ""
    return (f"host_sim: error: the Python module {name!r}{also} is missing from {sys.executable}: "
            "run tools/setup.sh once, then use its venv (. .venv/bin/activate)")


def entry(argv: list[str] | None = None) -> int:
    """host_sim.cli.main.main with the missing-module guard around its import and its run
    (subcommands import some modules only when they need them)."""
    try:
        from host_sim.cli.main import main
        return main(argv)
    except ModuleNotFoundError as exc:
        said = missing_module(exc)
        if said is None:
            raise
        print(said, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(entry())
