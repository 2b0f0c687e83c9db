"""Before a HIL run starts anything: listen on the channel and refuse a bus that already
carries the protocol's frames (another HIL run, or a firmware, is on it), naming them
(check_bus_free); and after it, the line that says the firmware saw two producers of
samples (two_producers_line)."""
from __future__ import annotations

import time
from typing import Any

from host_sim.bus.channel import Bus, open_bus
from host_sim.bus.protocol import database

# How long the bus is listened to before a run: a running firmware sends FW_ACTUATOR every
# tick (real time at its rate, lockstep at least every --lockstep-timeout-ms, 50 ms) and a
# telemetry group every 10 ticks; the slowest rate a HIL run uses, the emulated kernel's
# 25 Hz, shows 25 actuator frames and 2 telemetry groups in this time, an idle lockstep
# firmware 20 frames, and a plant at 25 Hz 25 samples.
LISTEN_S = 1.0


class BusBusy(ValueError):
    """The channel already carries the protocol's frames (a user error: exit 2)."""


def protocol_ids() -> dict[int, str]:
    """The DBC's frame ids and their names."""
    return {m.frame_id: m.name for m in database().messages}


def listen(bus: Bus, seconds: float = LISTEN_S) -> dict[int, int]:
    """How many frames of each of the protocol's ids arrived on the bus in seconds."""
    ids = protocol_ids()
    seen: dict[int, int] = {}
    b = open_bus(bus.channel, bus.interface, bus.bitrate)
    try:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            msg = b.recv(timeout=left)
            if msg is None:
                break
            fid = msg.arbitration_id
            if not (msg.is_error_frame or msg.is_extended_id or msg.is_remote_frame) \
                    and fid in ids:
                seen[fid] = seen.get(fid, 0) + 1
    finally:
        b.shutdown()
    return seen


def check_bus_free(bus: Bus, seconds: float = LISTEN_S) -> None:
    """Listen for seconds; raise BusBusy naming the protocol's ids seen, if any."""
    seen = listen(bus, seconds)
    if not seen:
        return
    ids = protocol_ids()
    named = ", ".join(f"0x{fid:03X} {ids[fid]} ({n})" for fid, n in sorted(seen.items()))
    raise BusBusy(
        f"{bus.channel} already carries the protocol's frames: {named} in {seconds:g} s of "
        "listening, so another HIL run or firmware is on this bus, and a second one would mix "
        "with it; stop the other run, or use another channel (-c) or bus")


def two_producers_line(fw: dict[str, Any]) -> str | None:
    """The line that says the firmware's summary shows the two-sources fault, or None."""
    n = int(fw.get("source_faults") or 0)
    if n <= 0:
        return None
    return (f"  TWO PRODUCERS: the firmware saw samples from two sources (its two-sources "
            f"fault {n} time{'s' if n != 1 else ''}; stale or repeated counters "
            f"{fw.get('bad_counter')}, plant restarts {fw.get('restarts')}): another plant "
            "sends on this bus, and the run is not the plant's alone")
