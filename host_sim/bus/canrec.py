"""A lean SocketCAN recorder: every frame on a channel into a candump -L style .log, until
SIGINT or SIGTERM. Standard library only, so it starts at once: python-can's own logger
imports its MF4 writer's asammdf (with pandas and sympy), 0.6 s here and over 30 s in the
emulated kernel, during which the run's first frames would go unrecorded.

    python -m host_sim.bus.canrec CHANNEL FILE.log

The file appears once the socket is bound: from then on every frame is in it.
"""
from __future__ import annotations

import signal
import socket
import struct
import sys
import time

FRAME = struct.Struct("=IB3x8s")
EFF, RTR, ERR = 0x80000000, 0x40000000, 0x20000000


def line(t: float, channel: str, can_id: int, dlc: int, data: bytes) -> str:
    """One frame as python-can's canutils reader reads it."""
    ident = f"{can_id & 0x1FFFFFFF:08X}" if can_id & EFF else f"{can_id & 0x7FF:03X}"
    body = "R" if can_id & RTR else data[:dlc].hex().upper()
    return f"({t:.6f}) {channel} {ident}#{body}\n"


def main(argv: list[str]) -> int:
    """Record until a signal; returns 0, or 2 for bad usage or a channel that cannot open."""
    if len(argv) != 2:
        print("usage: python -m host_sim.bus.canrec CHANNEL FILE.log", file=sys.stderr)
        return 2
    channel, path = argv
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        s.bind((channel,))
    except OSError as e:
        print(f"canrec: cannot open SocketCAN channel {channel!r}: {e}", file=sys.stderr)
        return 2
    s.settimeout(0.2)
    n = 0
    with open(path, "w", encoding="ascii") as out:
        while not stop:
            try:
                raw = s.recv(FRAME.size)
            except (TimeoutError, InterruptedError):
                continue
            t = time.time()
            if len(raw) != FRAME.size:
                continue
            can_id, dlc, data = FRAME.unpack(raw)
            if can_id & ERR:
                continue  # error frames: counted by the firmware, not logged
            out.write(line(t, channel, can_id, min(dlc, 8), data))
            n += 1
    print(f"canrec: {n} frames", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
