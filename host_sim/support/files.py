"""Reading the files users share (plant files, scenarios, campaigns, training files,
PARAMS.json, secrets) as input from someone else: a regular file only, at most a bounded
number of bytes, UTF-8 text, and TOML nested no deeper than a person writes it. Every refusal
is one ValueError that names the file and the limit.
"""
from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path
from typing import Any

# The most bytes of each kind of file host_sim reads: generous for anything a person writes
# (the library's largest plant file is 2 KB, a 64-neuron PARAMS.json about 60 KB).
TEXT_LIMIT = 1 << 20      # 1 MiB: plant files, scenarios, campaigns, training files
PARAMS_LIMIT = 4 << 20    # 4 MiB: PARAMS.json
TOML_DEPTH = 64           # arrays and inline tables, one inside the other


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_bytes(path: str | Path, what: str, limit: int = TEXT_LIMIT) -> bytes:
    """The bytes of a regular file of at most limit bytes (ValueError naming path, what
    it should be and the limit otherwise). A FIFO or a device is refused before it is
    opened, so nothing waits on it or reads it without end."""
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise ValueError(f"{path}: no such {what}") from None
    except PermissionError:
        raise ValueError(f"{path}: permission denied") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path}: is {_kind(st.st_mode)}, not a {what}")
    if st.st_size > limit:
        raise ValueError(f"{path}: {st.st_size} bytes, more than a {what} may have "
                         f"({limit} bytes)")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except PermissionError:
        raise ValueError(f"{path}: permission denied") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "rb") as fh:
            data = fh.read(limit + 1)  # a file that grew since stat() is bounded too
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what}: {exc.strerror}") from None
    if len(data) > limit:
        raise ValueError(f"{path}: more than a {what} may have ({limit} bytes)")
    return data


def read_text(path: str | Path, what: str, limit: int = TEXT_LIMIT) -> str:
    """read_bytes as UTF-8 text (ValueError naming the byte that is not)."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def toml_depth(text: str) -> int:
    """How deep arrays, inline tables and dotted keys nest in TOML text, strings and
    comments skipped (a conservative scan: brackets of table headers count one level, and
    each dot of a key before its '=' or in a header one more)."""
    depth = top = 0
    key_dots = 0
    in_key = True  # at the start of a line, before its '='
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            in_key, key_dots = depth == 0, 0
        elif c == "=":
            in_key = False
        elif c == "." and in_key:
            key_dots += 1
            top = max(top, depth + key_dots)
        if c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif c in "\"'":
            triple = text.startswith(c * 3, i)
            end = c * 3 if triple else c
            j = i + len(end)
            while j < n:
                if c == '"' and text[j] == "\\":
                    j += 2
                    continue
                if text.startswith(end, j):
                    break
                if not triple and text[j] == "\n":
                    break
                j += 1
            i = j + len(end) - 1
        elif c in "[{":
            depth += 1
            top = max(top, depth)
        elif c in "]}":
            depth = max(0, depth - 1)
        i += 1
    return top


def load_toml(path: str | Path, what: str, limit: int = TEXT_LIMIT) -> dict[str, Any]:
    """A TOML file read with read_text, nested at most TOML_DEPTH deep, parsed by tomllib
    (ValueError naming the file and what is wrong)."""
    text = read_text(path, what, limit)
    deep = toml_depth(text)
    if deep > TOML_DEPTH:
        raise ValueError(f"{path}: arrays, inline tables or dotted keys nested {deep} deep, "
                         f"more than a {what} may nest ({TOML_DEPTH})")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    except ValueError as exc:  # tomllib's own: an integer of more than 4300 digits
        raise ValueError(f"{path}: not valid TOML: {str(exc).split(':')[0]}") from None
    except RecursionError:
        raise ValueError(f"{path}: nested too deep to read (more than {TOML_DEPTH})") from None
