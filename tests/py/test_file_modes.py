"""host_sim's output files get the mode a plain open() would give them: 0666 less the umask
for a new file (0644 under umask 022, 0600 under 077), an overwritten file's own mode kept;
the temporary file of the atomic writer never decides it."""
from __future__ import annotations

import os
import stat
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from host_sim.support import atomic

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture()
def umask() -> Iterator[Callable[[int], None]]:
    """Set the process's umask inside a test; the old one comes back after it."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda m: os.umask(m) and None
    os.umask(old)


def _mode(p: Path) -> int:
    return stat.S_IMODE(p.stat().st_mode)


def _figure():  # noqa: ANN202 - a matplotlib Figure
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1], [0, 1])
    return fig


def _write_open(p: Path) -> None:
    with atomic.atomic_open(p, "wb") as f:
        f.write(b"bytes\n")


WRITERS: dict[str, Callable[[Path], None]] = {
    "atomic_open": _write_open,
    "write_text_atomic": lambda p: atomic.write_text_atomic(p, "x\n"),
    "savetxt_atomic": lambda p: atomic.savetxt_atomic(p, [[1.0, 2.0]], delimiter=","),
    "savefig_atomic": lambda p: atomic.savefig_atomic(_figure(), p),
}


@pytest.mark.parametrize("name", sorted(WRITERS))
@pytest.mark.parametrize(("mask", "expected"), [(0o022, 0o644), (0o077, 0o600),
                                                (0o002, 0o664)])
def test_a_new_file_follows_the_umask(tmp_path, umask, name, mask, expected) -> None:
    umask(mask)
    path = tmp_path / ("out.png" if name == "savefig_atomic" else "out.txt")
    WRITERS[name](path)
    assert path.stat().st_size > 0
    assert _mode(path) == expected, f"{name}: {oct(_mode(path))}"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary file is left


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_an_overwritten_file_keeps_its_mode(tmp_path, umask, name) -> None:
    umask(0o022)
    path = tmp_path / ("out.png" if name == "savefig_atomic" else "out.txt")
    path.write_text("old\n")
    os.chmod(path, 0o640)
    WRITERS[name](path)
    assert path.read_bytes() != b"old\n"
    assert _mode(path) == 0o640


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path, umask) -> None:
    umask(0o022)
    path = tmp_path / "out.txt"
    path.write_text("old\n")
    with pytest.raises(KeyboardInterrupt), atomic.atomic_open(path) as f:
        f.write("half")
        raise KeyboardInterrupt
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_command_output_under_umask_022(tmp_path) -> None:
    """`python -m host_sim run` in a process whose umask is 022: its CSV and JSON are 0644,
    as the files of any other program there."""
    out = tmp_path / "run"
    code = ("import os, runpy, sys; os.umask(0o022); "
            "sys.argv = ['host_sim', 'run', sys.argv[1], '--case', 'fixed', '--no-plots', "
            "'-q', '--out', sys.argv[2]]; runpy.run_module('host_sim', run_name='__main__')")
    r = subprocess.run([sys.executable, "-c", code,
                        str(REPO / "host_sim" / "scenarios" / "paper.toml"), str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    written = sorted(p for p in out.iterdir() if p.is_file())
    assert any(p.suffix == ".csv" for p in written), written
    for p in written:
        assert _mode(p) == 0o644, f"{p.name}: {oct(_mode(p))}"


def test_the_temporary_file_of_a_private_file_is_never_wider(tmp_path, umask,
                                                             monkeypatch) -> None:
    """An existing 0600 file, overwritten under umask 022: the temporary file beside it is
    created 0600 (not created 0644 and narrowed after: in between another user could open
    it and read what comes), and stays so while the new content is written."""
    umask(0o022)
    p = tmp_path / "secret.json"
    p.write_text("old")
    os.chmod(p, 0o600)
    real_open = os.open
    created: list[int] = []

    def recording_open(path: object, flags: int, mode: int = 0o777) -> int:
        fd = real_open(path, flags, mode)  # type: ignore[arg-type]
        if str(path).endswith(".part"):
            created.append(stat.S_IMODE(os.fstat(fd).st_mode))
        return fd

    monkeypatch.setattr(atomic.os, "open", recording_open)
    with atomic.atomic_open(p) as f:
        f.write("new")
        temps = [q for q in tmp_path.iterdir() if q.name.endswith(".part")]
        assert len(temps) == 1 and _mode(temps[0]) == 0o600
    assert created == [0o600]
    assert _mode(p) == 0o600 and p.read_text() == "new"
