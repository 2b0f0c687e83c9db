"""Output files that appear whole or not at all.

Each file is written under a temporary name in its own folder, flushed, then renamed over the
final name, so an interrupted run never leaves a half-written file under the final name.

The final file's mode is the one a plain open() would give it: a new file gets 0666 less the
umask (0644 under the usual umask 022, 0600 under 077; a default ACL of the folder applies as
well), and a file that is overwritten keeps its mode (its permission bits), as open(path, "w")
keeps it. The temporary file is created with that mode from the start, never wider.
"""
from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


def _create_beside(path: Path, mode: int = 0o666) -> tuple[int, Path]:
    """A new temporary file beside path, created as open() creates files: mode (0666), less
    the umask (the kernel applies it), exclusive; the descriptor and its name."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.part"
        try:
            return os.open(tmp, flags, mode), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"{path.parent}: no free temporary name beside {path.name}")


def _existing_mode(path: Path) -> int | None:
    """The permission bits of the regular file at path, None when there is none."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return stat.S_IMODE(st.st_mode) & 0o777 if stat.S_ISREG(st.st_mode) else None


@contextlib.contextmanager
def atomic_open(path: Path, mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """Open a temporary file beside path; on a clean exit it replaces path, else it is removed.

    The file ends with the mode open(path, "w") would leave: an existing file's, else 0666
    less the umask."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a directory; name a file to write")
    if not path.parent.is_dir():
        raise ValueError(f"{path.parent}: no such folder (or not a folder)")
    keep = _existing_mode(path)  # the temporary file is never wider than the final one
    fd, tmp = _create_beside(path, 0o666 if keep is None else keep)
    try:
        if keep is not None:
            os.fchmod(fd, keep)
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
