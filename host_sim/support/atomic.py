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
from typing import IO, Any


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


def savetxt_atomic(path: Path, data: Any, **kwargs: Any) -> None:
    """numpy.savetxt into path atomically."""
    import numpy as np
    with atomic_open(path) as f:
        np.savetxt(f, data, **kwargs)


def savefig_atomic(fig: Any, path: Path, **kwargs: Any) -> None:
    """Figure.savefig into path atomically (the format from the file's suffix)."""
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format=Path(path).suffix.lstrip(".") or "png", **kwargs)


def output_dir(path: str | Path) -> Path:
    """An output folder, created with its parents; ValueError when path is a file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{path}: exists and is not a folder; name a folder for the output "
                         "(it is created if missing)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ValueError(f"{path}: cannot be a folder: a part of it is a file") from None
    except PermissionError:
        raise ValueError(f"{path}: permission denied") from None
    return path
