"""Property: every plant file, scenario and campaign someone shares is either accepted and sane
or refused with a ValueError whose lines each name the file (and where in it), within 2 s of
CPU, with no warning, no file created anywhere and no child process (tests/fuzz/files_check.py
says how each is checked; tests/fuzz/files_gen.py how the files are made).

The files are built from the schemas (and the library's files), then mutated: keys dropped,
copied under a misspelt name, retyped; numbers at their extremes; expressions bent; paths
pointed at a directory, /dev/zero, a FIFO, a symbolic link loop or nothing; the TOML broken or
nested deep. `make fuzz` runs the same property for FUZZ_SECONDS (tests/fuzz/fuzz_files.py).

FILES_PROPERTY_EXAMPLES sets the examples per kind (default 200, about 25 s in all here);
FILES_PROPERTY_EXAMPLES=2000 for a longer search.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import pytest
from hypothesis import HealthCheck, Phase, given, note, settings, target
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fuzz"))
import files_check  # noqa: E402
import files_gen  # noqa: E402

T = TypeVar("T")
EXAMPLES = int(os.environ.get("FILES_PROPERTY_EXAMPLES", "200"))
KINDS = ["plant", "scenario", "campaign"]
# no explain phase: it traces the code it reruns, and the CPU a load takes is the property's
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, database=None,
                    phases=[Phase.explicit, Phase.generate, Phase.target, Phase.shrink],
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


class HypothesisDraw:
    """A files_gen.Draw from hypothesis's st.data() (so a failure shrinks)."""

    def __init__(self, data: Any) -> None:
        self.data = data

    def choice(self, options: Sequence[T]) -> T:
        return self.data.draw(st.sampled_from(options))

    def integer(self, lo: int, hi: int) -> int:
        return self.data.draw(st.integers(lo, hi))


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The examples' folder, after one load of each kind (the lazy imports done, so their
    byte code is not a file the property sees written)."""
    base = tmp_path_factory.mktemp("files")
    files_check.warm_up(base / "warm")
    return base


def _show(case: files_gen.Case) -> None:
    note(f"{case.kind}: {'; '.join(case.note) or 'unmutated'}")
    for name, data in case.files.items():
        if name != "params.json":
            note(f"--- {name}\n{data[:3000]!r}")


@pytest.mark.parametrize("kind", KINDS)
@SETTINGS
@given(data=st.data())
def test_a_shared_file_is_sane_or_refused_by_name(root: Path, kind: str, data: Any) -> None:
    case = files_gen.gen_case(HypothesisDraw(data), kind)
    _show(case)
    target(files_check.check(case, root / kind).cpu, label="CPU seconds of the load")


@pytest.mark.parametrize("kind", KINDS)
@settings(SETTINGS, max_examples=max(EXAMPLES // 4, 5))
@given(data=st.data())
def test_a_file_built_from_the_schema_is_accepted(root: Path, kind: str, data: Any) -> None:
    case = files_gen.gen_case(HypothesisDraw(data), kind, mutate=False)
    _show(case)
    out = files_check.check(case, root / f"valid-{kind}")
    assert out.accepted, out.text


def test_the_property_sees_what_it_forbids(root: Path) -> None:
    """The checker itself: a loader that writes a file, starts a process, warns or raises
    something other than a ValueError fails the property."""
    import subprocess
    import warnings

    def writes(path: Path) -> str:
        (path.parent / "new.txt").write_text("x")
        return "wrote"

    def spawns(path: Path) -> str:
        subprocess.run(["true"], check=False)
        return "spawned"

    def warns(path: Path) -> str:
        warnings.warn("careful", RuntimeWarning, stacklevel=1)
        return "warned"

    def unnamed(path: Path) -> str:
        raise ValueError("something is wrong")

    def other(path: Path) -> str:
        raise KeyError("x")

    case = files_gen.gen_case(files_gen.RandomDraw(__import__("random").Random(1)), "plant",
                              mutate=False)
    for loader, words in ((writes, "forbidden: open"), (spawns, "forbidden: subprocess"),
                          (warns, "printed a warning"), (unnamed, "names no file"),
                          (other, "KeyError")):
        saved = files_check.LOADERS["plant"]
        files_check.LOADERS["plant"] = loader
        try:
            with pytest.raises(files_check.PropertyFailed, match=words):
                files_check.check(case, root / "self")
        finally:
            files_check.LOADERS["plant"] = saved
    assert not (root / "self" / "new.txt").exists()
