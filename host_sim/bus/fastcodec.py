"""The plant's hot path: frame layouts compiled once from the DBC, and a table CRC-8.

cantools encodes a frame in about 2.2 us and crccheck's CRC takes 4.7 us (a bit loop in
Python); at 1 kHz with three to five frames each way that is a tenth of the period. Here each
message of firmware/comm/rbfctl.dbc whose signals are whole little-endian bytes, or bit
fields inside one byte (the status and flag bits), becomes one struct format, built from
the cantools database at start: the DBC stays the single source of ids, layouts, scales and
offsets. The CRC-8/SAE-J1850 is a 256-entry table generated from the polynomial.
tests/py/test_fastcodec.py checks both against cantools and crccheck on random values for
every message.
"""
from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from host_sim.bus import protocol

POLY, INIT, XOR_OUT = 0x1D, 0xFF, 0xFF


def _crc_table() -> tuple[int, ...]:
    out = []
    for b in range(256):
        c = b
        for _ in range(8):
            c = ((c << 1) ^ POLY) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        out.append(c)
    return tuple(out)


TABLE = _crc_table()


def crc8(data: bytes) -> int:
    """CRC-8/SAE-J1850 by table: the same value as protocol.crc8 (crccheck)."""
    c = INIT
    t = TABLE
    for b in data:
        c = t[c ^ b]
    return c ^ XOR_OUT


def frame_crc(frame_id: int, payload: bytes) -> int:
    """The protocol's CRC of a frame: id low, id high, the payload without byte 1."""
    c = TABLE[INIT ^ (frame_id & 0xFF)]
    c = TABLE[c ^ ((frame_id >> 8) & 0xFF)]
    c = TABLE[c ^ payload[0]]
    for b in payload[2:8]:
        c = TABLE[c ^ b]
    return c ^ XOR_OUT


@dataclass(frozen=True)
class Layout:
    """One message: its id, a struct format over the 8 bytes, and its fields in order. A
    field is one whole-byte signal, or one byte of bit signals (bits: (name, offset, length)
    each, unsigned, scale 1)."""

    name: str
    frame_id: int
    fmt: struct.Struct
    signals: tuple[str, ...]
    scale: tuple[float, ...]
    offset: tuple[float, ...]
    is_float: tuple[bool, ...]
    has_crc: bool
    bits: tuple[tuple[tuple[str, int, int], ...], ...] = ()  # per field; () = whole bytes

    def encode(self, values: Mapping[str, float]) -> bytes:
        """The payload (CRC in byte 1 where the message has one); absent signals are 0."""
        raw: list[float] = []
        for k, (name, sc, off, fl) in enumerate(zip(self.signals, self.scale, self.offset,
                                                     self.is_float)):
            group = self.bits[k] if self.bits else ()
            if group:
                raw.append(sum((int(values.get(n, 0)) & ((1 << ln) - 1)) << o
                               for n, o, ln in group))
                continue
            v = values.get(name, 0)
            raw.append((v - off) / sc if fl else int(round((v - off) / sc)))
        data = self.fmt.pack(*raw)
        if self.has_crc:
            data = data[:1] + bytes([frame_crc(self.frame_id, data)]) + data[2:]
        return data

    def decode(self, data: bytes) -> dict[str, float]:
        """The physical values of a payload (no CRC check: see check_crc)."""
        raw = self.fmt.unpack(data)
        out: dict[str, float] = {}
        for k, (name, r, sc, off) in enumerate(zip(self.signals, raw, self.scale, self.offset)):
            group = self.bits[k] if self.bits else ()
            if group:
                for n, o, ln in group:
                    out[n] = (r >> o) & ((1 << ln) - 1)
            else:
                out[name] = r * sc + off
        return out

    def check_crc(self, data: bytes) -> bool:
        """Whether byte 1 holds the frame's CRC (True for messages without one)."""
        return (not self.has_crc) or (len(data) == 8 and frame_crc(self.frame_id, data)
                                      == data[1])


_CODES = {(8, False): "B", (8, True): "b", (16, False): "H", (16, True): "h",
          (32, False): "I", (32, True): "i", (64, False): "Q", (64, True): "q"}


def compile_layout(msg) -> Layout:  # noqa: ANN001 - a cantools Message
    """A Layout for a cantools message; ValueError if a signal is neither whole bytes nor an
    unsigned bit field inside one byte."""
    fields: list[tuple[int, int, str, Any]] = []
    groups: dict[int, list[Any]] = {}
    for s in msg.signals:
        if s.byte_order != "little_endian":
            raise ValueError(f"{msg.name}.{s.name}: not a little-endian signal")
        if s.start % 8 or s.length % 8:
            if (s.start // 8 != (s.start + s.length - 1) // 8 or s.is_signed or s.is_float
                    or s.scale != 1 or s.offset != 0):
                raise ValueError(f"{msg.name}.{s.name}: neither whole bytes nor an unsigned "
                                 "bit field inside one byte")
            groups.setdefault(s.start // 8, []).append(s)
            continue
        code = {32: "f", 64: "d"}[s.length] if s.is_float else \
            _CODES[(s.length, bool(s.is_signed))]
        fields.append((s.start // 8, s.length // 8, code, s))
    for byte, sigs in groups.items():
        fields.append((byte, 1, "B", tuple(sigs)))
    fields.sort(key=lambda f: f[0])
    fmt, pos = "<", 0
    for start, size, code, _ in fields:
        if start < pos:
            raise ValueError(f"{msg.name}: overlapping signals")
        fmt += "x" * (start - pos) + code
        pos = start + size
    fmt += "x" * (msg.length - pos)
    names, scale, offset, is_float, bits = [], [], [], [], []
    for _, _, _, f in fields:
        if isinstance(f, tuple):  # a byte of bit fields
            names.append("+".join(s.name for s in f))
            scale.append(1.0)
            offset.append(0.0)
            is_float.append(False)
            bits.append(tuple((s.name, s.start % 8, s.length) for s in f))
        else:
            names.append(f.name)
            scale.append(float(f.scale))
            offset.append(float(f.offset))
            is_float.append(bool(f.is_float))
            bits.append(())
    return Layout(name=msg.name, frame_id=msg.frame_id, fmt=struct.Struct(fmt),
                  signals=tuple(names), scale=tuple(scale), offset=tuple(offset),
                  is_float=tuple(is_float), has_crc=any(n == "Crc" for n in names),
                  bits=tuple(bits) if any(bits) else ())


_LAYOUTS: dict[str, Layout] | None = None


def layouts() -> dict[str, Layout]:
    """Every message of the DBC, by name (compiled once)."""
    global _LAYOUTS  # noqa: PLW0603
    if _LAYOUTS is None:
        _LAYOUTS = {m.name: compile_layout(m) for m in protocol.database().messages}
    return _LAYOUTS


class SampleEncoder:
    """PLANT_TIME and PLANT_X1..Xn of one sample as (id, payload) pairs, the layouts bound
    once: what protocol.sample_frames gives, without cantools or python-can in the loop."""

    def __init__(self, order: int) -> None:
        lay = layouts()
        self.time = lay["PLANT_TIME"]
        self.xs = [lay[f"PLANT_X{i + 1}"] for i in range(order)]
        self.order = order

    def frames(self, counter: int, time_us: int, x: Sequence[float],
               flags: int = 0) -> list[tuple[int, bytes]]:
        c = counter & 0xFF
        out = [(self.time.frame_id, self.time.encode(
            {"Counter": c, "TimeUs": time_us & 0xFFFFFFFF, "NStates": len(x),
             **protocol.flag_signals(flags)}))]
        for i, lay in enumerate(self.xs):
            out.append((lay.frame_id, lay.encode({"Counter": c, f"X{i + 1}": float(x[i])})))
        return out
