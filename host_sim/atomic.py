"""Output files that appear whole or not at all.

Each file is written under a temporary name in its own folder, flushed, then renamed over the
final name, so an interrupted run never leaves a half-written file under the final name.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO


@contextlib.contextmanager
def atomic_open(path: Path, mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """Open a temporary file beside path; on a clean exit it replaces path, else it is removed."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a directory; name a file to write")
    if not path.parent.is_dir():
        raise ValueError(f"{path.parent}: no such folder (or not a folder)")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, mode, encoding=None if "b" in mode else encoding) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    """Write text to path atomically (see atomic_open)."""
    with atomic_open(path) as f:
        f.write(text)
