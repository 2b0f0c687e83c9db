"""The rbfctl CAN protocol on the Python side: cantools on the DBC, plus CRC-8 and counters.

firmware/comm/rbfctl.dbc is the single source of truth for ids, layouts and ranges; this
module adds the CRC-8/SAE-J1850 (crccheck) over (id low, id high, payload without byte 1), as
firmware/comm/protocol.c does.
"""
from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass

import can
import cantools
from crccheck.crc import Crc8SaeJ1850

from host_sim.support.paths import DBC

FLAG_LOCKSTEP, FLAG_RESTART = 0x01, 0x02
STATUS_BITS = {"mag_limit": 0x01, "slew_limit": 0x02, "switching": 0x04, "safe": 0x08,
               "frozen": 0x10, "stale": 0x20, "jump": 0x40}
# the one-bit signals of FW_ACTUATOR (byte 6) and PLANT_TIME (byte 7) by their bit
STATUS_SIGNALS = {"MagLimit": 0x01, "SlewLimit": 0x02, "Switching": 0x04, "Safe": 0x08,
                  "Frozen": 0x10, "Stale": 0x20, "SafeJump": 0x40}
FLAG_SIGNALS = {"Lockstep": FLAG_LOCKSTEP, "Restart": FLAG_RESTART}


def status_signals(status: int) -> dict[str, int]:
    """FW_ACTUATOR's one-bit signals of a PROTO_STATUS_* value."""
    return {name: int(bool(status & bit)) for name, bit in STATUS_SIGNALS.items()}


def status_value(signals: Mapping[str, float]) -> int:
    """The PROTO_STATUS_* value of decoded FW_ACTUATOR signals."""
    return sum(bit for name, bit in STATUS_SIGNALS.items() if signals.get(name))


def flag_signals(flags: int) -> dict[str, int]:
    """PLANT_TIME's flag signals of a PROTO_FLAG_* value (bits above them: FlagsReserved)."""
    out = {name: int(bool(flags & bit)) for name, bit in FLAG_SIGNALS.items()}
    out["FlagsReserved"] = flags >> 2
    return out

_DB = None


def database() -> cantools.database.can.Database:
    """The protocol database (loaded once)."""
    global _DB  # noqa: PLW0603
    if _DB is None:
        db = cantools.database.load_file(str(DBC))
        assert isinstance(db, cantools.database.can.Database)
        _DB = db
    return _DB


def crc8(data: bytes) -> int:
    """CRC-8/SAE-J1850: poly 0x1D, init 0xFF, xor-out 0xFF; crc8(b"123456789") == 0x4B
    (crccheck's table-driven implementation)."""
    return int(Crc8SaeJ1850.calc(data))


def frame_crc(frame_id: int, payload: bytes) -> int:
    """The protocol's CRC of one frame."""
    return crc8(bytes([frame_id & 0xFF, (frame_id >> 8) & 0xFF, payload[0]]) + payload[2:8])


def seal(frame_id: int, payload: bytes) -> bytes:
    """Payload with its CRC in byte 1."""
    b = bytearray(payload)
    b[1] = frame_crc(frame_id, bytes(b))
    return bytes(b)


def encode(name: str, **signals: float) -> can.Message:
    """A message of the DBC by name; Counter/Crc frames get their CRC."""
    msg = database().get_message_by_name(name)
    values: dict[str, float] = {s.name: 0 for s in msg.signals}
    values.update(signals)
    data = msg.encode(values, strict=False)
    if "Crc" in values:
        data = seal(msg.frame_id, data)
    return can.Message(arbitration_id=msg.frame_id, data=data, is_extended_id=False)


def sample_frames(counter: int, time_us: int, x: list[float], flags: int = 0) -> list[can.Message]:
    """PLANT_TIME and PLANT_X1..Xn of one sample (x as float32, as the firmware reads it)."""
    frames = [encode("PLANT_TIME", Counter=counter & 0xFF, TimeUs=time_us & 0xFFFFFFFF,
                     NStates=len(x), **flag_signals(flags))]
    for i, v in enumerate(x):
        frames.append(encode(f"PLANT_X{i + 1}", Counter=counter & 0xFF, **{f"X{i + 1}": v}))
    return frames


@dataclass
class Actuator:
    """A decoded FW_ACTUATOR frame."""

    counter: int
    u: float
    status: int
    echo: int
    timestamp: float

    def has(self, bit: str) -> bool:
        """Whether a status bit (see STATUS_BITS) is set."""
        return bool(self.status & STATUS_BITS[bit])


def decode_actuator(msg: can.Message) -> Actuator | None:
    """FW_ACTUATOR with a good CRC and length, else None."""
    if msg.arbitration_id != 0x180 or len(msg.data) != 8:
        return None
    data = bytes(msg.data)
    if frame_crc(0x180, data) != data[1]:
        return None
    u = struct.unpack_from("<f", data, 2)[0]
    return Actuator(counter=data[0], u=u, status=data[6], echo=data[7], timestamp=msg.timestamp)


def decode_telemetry(msg: can.Message) -> tuple[str, dict] | None:
    """(message name, signals) of a telemetry frame, else None."""
    if not 0x200 <= msg.arbitration_id <= 0x206:
        return None
    m = database().get_message_by_frame_id(msg.arbitration_id)
    return m.name, dict(m.decode(bytes(msg.data), decode_choices=False))
