"""Bus logs: the frames of a run as candump .log, Vector .asc and .blf, and ASAM MDF 4 .mf4,
each frame's direction marked from the plant's node."""
from __future__ import annotations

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
    appears whole or not at all (written to a .part first). The .mf4 writer is the slow one:
    about 50 us a frame, 6 s for a 20 s run at 1 kHz."""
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
            for m in msgs:
                log.on_message_received(m)
        tmp.replace(path)
        paths.append(str(path))
    return paths


_SENDERS: dict[int, list[str]] | None = None


def mark_direction(msg: can.Message, node: str = "PLANT") -> can.Message:
    """msg with is_rx False when node sends its id (the DBC's senders), True otherwise."""
    global _SENDERS  # noqa: PLW0603
    if _SENDERS is None:
        _SENDERS = {m.frame_id: list(m.senders) for m in database().messages}
    msg.is_rx = node not in _SENDERS.get(msg.arbitration_id, [])
    return msg
