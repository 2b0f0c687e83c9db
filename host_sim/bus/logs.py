"""Bus logs: the frames of a run as candump .log, Vector .asc and .blf, and ASAM MDF 4 .mf4,
each frame's direction marked from the plant's node."""
from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import can

from host_sim.bus.protocol import database
from host_sim.support.deferred_mf4 import mf4

LOG_SUFFIXES = (".log", ".asc", ".blf", ".mf4")


def write_logs(msgs: list[can.Message], stem: Path,
               suffixes: tuple[str, ...] = LOG_SUFFIXES) -> list[str]:
    """The frames as a candump .log, a Vector .asc and .blf, and an ASAM MDF 4 .mf4 (python-can's
    writers; the .mf4 through asammdf, which reads it back with the DBC:
    `MDF(path).extract_bus_logging({"CAN": [(DBC, 0)]})`), or those of suffixes. Each file
    appears whole or not at all (written to a .part first), with the mode open() gives a new
    file (0666 less the umask). The .mf4's start time (its header's start_time) is the first
    frame's time, so that asammdf shows the frames from 0 s (python-can's writer would take
    the time of the conversion). The .mf4 writer is the slow one: about 50 us a frame, 6 s for
    a 20 s run at 1 kHz."""
    unknown = set(suffixes) - set(LOG_SUFFIXES)
    if unknown:
        raise ValueError(f"log formats {sorted(unknown)}: expected some of {LOG_SUFFIXES}")
    writers: dict[str, Any] = {".log": can.CanutilsLogWriter, ".asc": can.ASCWriter,
                               ".blf": can.BLFWriter}
    if ".mf4" in suffixes:
        writers[".mf4"] = mf4().MF4Writer
    paths = []
    for suffix in [x for x in LOG_SUFFIXES if x in suffixes]:
        path = stem.with_suffix(suffix)
        tmp = path.with_name(path.name + ".part")
        with writers[suffix](str(tmp)) as log:
            if suffix == ".mf4":
                start_mf4_at(log, msgs)
            for m in msgs:
                log.on_message_received(m)
        tmp.replace(path)
        paths.append(str(path))
    return paths


def first_time(msgs: list[can.Message]) -> float | None:
    """The first frame's timestamp (seconds since the epoch), None without frames or times."""
    times = [m.timestamp for m in msgs if m.timestamp is not None]
    return times[0] if times else None


def start_mf4_at(writer: Any, msgs: list[can.Message]) -> None:
    """Set a fresh python-can MF4Writer's start time to the first frame's time: the header's
    start_time and the offset the writer subtracts from each frame (python-can 4.x keeps it
    in _start_time and last_timestamp). No frames: the writer's own start is kept."""
    t0 = first_time(msgs)
    if t0 is None:
        return
    for attr in ("_mdf", "_start_time", "last_timestamp"):
        if not hasattr(writer, attr):
            raise RuntimeError(f"python-can's MF4Writer has no {attr}: this python-can "
                               f"({can.__version__}) is not one host_sim knows")
    writer._mdf.header.start_time = datetime.fromtimestamp(t0, tz=UTC)
    writer._start_time = writer.last_timestamp = t0


_SENDERS: dict[int, list[str]] | None = None


def mark_direction(msg: can.Message, node: str = "PLANT") -> can.Message:
    """msg with is_rx False when node sends its id (the DBC's senders), True otherwise."""
    global _SENDERS  # noqa: PLW0603
    if _SENDERS is None:
        _SENDERS = {m.frame_id: list(m.senders) for m in database().messages}
    msg.is_rx = node not in _SENDERS.get(msg.arbitration_id, [])
    return msg
