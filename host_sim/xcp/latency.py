"""How long the firmware's XCP slave takes to answer: command round trips over the bus.

A raw python-can client, not pyxcp, so the figure is the slave's and the transport's, not a
master library's: CONNECT, then GET_STATUS (a one-byte command every slave answers, locked or
not) again and again, each timed from the send to its response on the slave's identifier,
then DISCONNECT. In the real-time Linux firmware a command is answered when it arrives, not
with the next tick (hal/linux/main.c), so the round trip is the transport's and the loop's
wake-up, well under a period; the MCU answers in its control tick (docs/xcp.md).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import can

CONNECT = bytes([0xFF, 0x00])
GET_STATUS = bytes([0xFD])
DISCONNECT = bytes([0xFE])


@dataclass
class RoundTrips:
    """Round trips in microseconds, and the commands that got no answer in time."""

    us: list[float]
    lost: int

    def percentile(self, q: float) -> float:
        """The q-quantile (0..1) of the round trips, nearest rank; NaN without any."""
        if not self.us:
            return float("nan")
        s = sorted(self.us)
        return s[min(len(s) - 1, max(0, math.ceil(q * len(s)) - 1))]

    def line(self, where: str) -> str:
        """The bench's form: `xcp: command round trip p50 X us, p99 Y us (...)`."""
        return (f"xcp: command round trip p50 {self.percentile(0.5):.0f} us, p99 "
                f"{self.percentile(0.99):.0f} us ({len(self.us)} GET_STATUS, {self.lost} "
                f"unanswered; {where})")


def _ask(bus: can.BusABC, cmd_id: int, res_id: int, data: bytes,
         timeout: float) -> tuple[bytes | None, float]:
    """Send data on cmd_id; the first answer on res_id and the round trip in us (an answer
    still queued from an earlier command that timed out is dropped first)."""
    while bus.recv(timeout=0.0) is not None:
        pass
    t0 = time.perf_counter()
    bus.send(can.Message(arbitration_id=cmd_id, data=data, is_extended_id=False))
    end = t0 + timeout
    while True:
        left = end - time.perf_counter()
        if left <= 0:
            return None, float("nan")
        m = bus.recv(timeout=left)
        if m is not None and m.arbitration_id == res_id and not m.is_error_frame and \
                len(m.data) >= 1 and m.data[0] in (0xFF, 0xFE):
            return bytes(m.data), (time.perf_counter() - t0) * 1e6


def round_trips(bus: can.BusABC, count: int = 1000, cmd_id: int = 0x7F0, res_id: int = 0x7F1,
                timeout: float = 0.5, gap_s: float = 0.0) -> RoundTrips:
    """count GET_STATUS round trips on an open bus (CONNECT first, DISCONNECT after);
    ValueError when the slave does not answer CONNECT."""
    # no receive filter: over the CAN-socket stand-in a filtered socket can be readable for a
    # frame the filter then drops, and a recv that should not wait blocks; _ask sorts by id
    answer, _ = _ask(bus, cmd_id, res_id, CONNECT, timeout)
    if answer is None or answer[0] != 0xFF:
        raise ValueError(f"no XCP slave answered CONNECT on 0x{cmd_id:03X}/0x{res_id:03X} "
                         f"within {timeout:g} s: is the firmware running with XCP on?")
    us: list[float] = []
    lost = 0
    for _ in range(count):
        answer, rt = _ask(bus, cmd_id, res_id, GET_STATUS, timeout)
        if answer is None:
            lost += 1
        else:
            us.append(rt)
        if gap_s > 0:
            time.sleep(gap_s)
    _ask(bus, cmd_id, res_id, DISCONNECT, timeout)
    return RoundTrips(us, lost)
