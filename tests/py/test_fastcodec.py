"""The plant's fast codec against cantools and crccheck, on random values, for every message
of the DBC (the DBC stays the single source)."""
from __future__ import annotations

import random

import pytest

from host_sim.bus import fastcodec, protocol


def test_the_table_crc_is_crccheck_on_random_data() -> None:
    rng = random.Random(1)
    assert fastcodec.crc8(b"123456789") == 0x4B
    for _ in range(2000):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 12)))
        assert fastcodec.crc8(data) == protocol.crc8(data)
    for _ in range(2000):
        fid, payload = rng.randrange(0x800), bytes(rng.randrange(256) for _ in range(8))
        assert fastcodec.frame_crc(fid, payload) == protocol.frame_crc(fid, payload)


def _random_values(msg, rng: random.Random) -> dict[str, float]:
    out = {}
    for s in msg.signals:
        lo = s.minimum if s.minimum is not None else 0
        hi = s.maximum if s.maximum is not None else 0
        if s.is_float:
            import struct
            v = rng.uniform(lo, hi)
            out[s.name] = struct.unpack("<f", struct.pack("<f", v))[0] if s.length == 32 else v
        else:
            out[s.name] = rng.randint(int(lo), int(hi))
    return out


@pytest.mark.parametrize("name", sorted(m.name for m in protocol.database().messages))
def test_every_message_encodes_and_decodes_as_cantools_does(name: str) -> None:
    db = protocol.database()
    msg = db.get_message_by_name(name)
    lay = fastcodec.layouts()[name]
    assert lay.frame_id == msg.frame_id
    rng = random.Random(hash(name) & 0xFFFF)
    for _ in range(300):
        values = _random_values(msg, rng)
        ref = msg.encode(values, strict=False)
        if "Crc" in values:
            ref = protocol.seal(msg.frame_id, ref)
        fast = lay.encode(values)
        assert fast == ref, (name, values)
        assert lay.check_crc(fast)
        decoded = lay.decode(fast)
        expect = msg.decode(ref, decode_choices=False, scaling=True)
        assert decoded.keys() == expect.keys()
        for k, v in expect.items():
            assert decoded[k] == pytest.approx(v, rel=1e-12, abs=0), (name, k)
    if lay.has_crc:
        bad = bytearray(lay.encode(_random_values(msg, rng)))
        bad[0] ^= 0x01
        assert not lay.check_crc(bytes(bad))


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_sample_frames_are_canbus_sample_frames(order: int) -> None:
    rng = random.Random(order)
    enc = fastcodec.SampleEncoder(order)
    for _ in range(200):
        x = [rng.uniform(-100, 100) for _ in range(order)]
        counter, t_us, flags = rng.randrange(256), rng.randrange(2**32), rng.randrange(4)
        ref = protocol.sample_frames(counter, t_us, x, flags)
        fast = enc.frames(counter, t_us, x, flags)
        assert [(m.arbitration_id, bytes(m.data)) for m in ref] == fast


@pytest.mark.parametrize("sig", ['S : 4|8@1+ (1,0) [0|255]',     # across two bytes
                                 'S : 3|5@1- (1,0) [-16|15]',     # a signed bit field
                                 'S : 3|5@1+ (2,0) [0|62]'])      # a scaled one
def test_a_signal_neither_whole_bytes_nor_a_plain_bit_field_is_refused(sig: str) -> None:
    import cantools
    db = cantools.database.load_string(
        f'VERSION ""\nBU_: A\nBO_ 1 M: 8 A\n SG_ {sig} "" A\n', "dbc")
    with pytest.raises(ValueError, match="neither whole bytes nor"):
        fastcodec.compile_layout(db.messages[0])


def test_bit_fields_of_one_byte_share_it() -> None:
    """FW_ACTUATOR's seven status bits are one byte of the layout, each its own signal."""
    lay = fastcodec.layouts()["FW_ACTUATOR"]
    data = lay.encode({"Counter": 1, "U": 2.0, "Echo": 3, **protocol.status_signals(0x25)})
    assert data[6] == 0x25
    assert protocol.status_value(lay.decode(data)) == 0x25
    assert protocol.decode_actuator(__import__("can").Message(
        arbitration_id=0x180, data=data)).status == 0x25
