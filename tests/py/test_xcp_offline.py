"""XCP without a bus: the A2L files of both images parse with an independent parser and agree
with the DWARF; the master's seed & key (siphash24) is the firmware's (C, through ctypes)."""
from __future__ import annotations

import ctypes
import os

import pytest

from conftest import REPO
from host_sim.xcp import a2l, key

HOST_ELF = REPO / "build" / "host" / "firmware"
TARGET_ELF = REPO / "build" / "target" / "rbfctl.elf"
LIB = REPO / "build" / "host" / "libctl_sil.so"


@pytest.mark.parametrize("elf", [HOST_ELF, TARGET_ELF], ids=["host", "stm32f4"])
def test_the_a2l_parses_and_matches_the_dwarf(tmp_path, elf) -> None:
    """pya2ldb reads back every MEASUREMENT and CHARACTERISTIC at the DWARF's address, type
    and limits, with units, the fault state's verbal table and the XCP_ON_CAN block."""
    import pya2l
    import pya2l.model as model
    if not elf.exists():
        pytest.skip(f"{elf} not built (make all / make target)")
    out = tmp_path / "rbfctl.a2l"
    n = a2l.write(elf, out, can_id_cmd=0x6A0, can_id_res=0x6A1)
    objs = a2l.objects(elf)
    assert n == len(objs) > 100
    os.chdir(tmp_path)  # pya2ldb may write next to its input
    s = pya2l.import_a2l(str(out), in_memory=True, progress_bar=False, loglevel="ERROR")
    meas = {m.name: m for m in s.query(model.Measurement).all()}
    chars = {c.name: c for c in s.query(model.Characteristic).all()}
    assert set(meas) | set(chars) == set(objs) and not set(meas) & set(chars)
    for name, o in objs.items():
        if o.calibration:
            c = chars[name]
            assert (c.address, c.type, c.lowerLimit, c.upperLimit) == (
                o.address, "VALUE", o.lower, o.upper)
            assert c.deposit == f"RL_{o.a2l_type}"
        else:
            m = meas[name]
            assert (m.ecu_address.address, m.datatype) == (o.address, o.a2l_type)
    assert objs["k_s"].unit == "1/s" and chars["k_s"].conversion == "CM_1_per_s"
    units = {cm.name: cm.unit for cm in s.query(model.CompuMethod).all()}
    assert units["CM_m_per_s"] == "m/s" and units["CM_N"] == "N"
    vtab = s.query(model.CompuVtab).one()
    assert [(p.inVal, p.outVal) for p in vtab.pairs] == [(0, "RUNNING"), (1, "WAITING"),
                                                           (2, "STALE")]
    raw = " ".join(i.raw for i in s.query(model.IfData).all())
    assert "CAN_ID_MASTER 0x6A0" in raw and "CAN_ID_SLAVE 0x6A1" in raw
    assert objs["theta_f_16"].address == objs["theta_f_0"].address + 16 * 4


def test_host_and_target_layouts_differ_where_the_abi_does() -> None:
    """The two images' app_t differ (the A2L is per image), yet name the same objects."""
    if not TARGET_ELF.exists():
        pytest.skip("make target first")
    host, target = a2l.objects(HOST_ELF), a2l.objects(TARGET_ELF)
    assert host.keys() == target.keys()
    assert any(host[k].address != target[k].address for k in host)
    assert host["S"].a2l_type == target["S"].a2l_type == "FLOAT32_IEEE"


def test_an_elf_without_the_firmware_is_a_clear_error(tmp_path) -> None:
    bad = tmp_path / "x.elf"
    bad.write_bytes(b"\x7fELF" + bytes(60))
    with pytest.raises(ValueError, match="not a readable ELF"):
        a2l.objects(bad)
    with pytest.raises(ValueError, match="no type app_t"):
        a2l.objects(REPO / "build" / "host" / "canshim_hub")


def _c_key(secret: bytes, seed: bytes, resource: int) -> bytes:
    lib = ctypes.CDLL(str(LIB))
    out = (ctypes.c_uint8 * 6)()
    lib.xcp_key(ctypes.c_char_p(secret), ctypes.c_char_p(seed), ctypes.c_uint8(resource), out)
    return bytes(out)


def test_the_master_key_is_the_firmware_key() -> None:
    """Random secrets and seeds: host_sim.xcp.key (the siphash24 package) == xcp_key (C)."""
    import random
    rng = random.Random(7)
    for _ in range(200):
        secret = bytes(rng.randrange(256) for _ in range(16))
        seed = bytes(rng.randrange(256) for _ in range(6))
        res = rng.choice((1, 4))
        assert key.key_for(secret, seed, res) == _c_key(secret, seed, res)
    assert key.key_for(bytes(16), bytes(6), 1) != key.key_for(bytes(16), bytes(6), 4)


def test_the_c_siphash_is_the_reference_on_every_length() -> None:
    """All 64 message lengths of the reference vectors, and random keys, against the package."""
    import random

    import siphash24
    lib = ctypes.CDLL(str(LIB))
    lib.siphash24.restype = ctypes.c_uint64
    rng = random.Random(3)
    for n in range(64):
        key = bytes(range(16)) if n % 2 else bytes(rng.randrange(256) for _ in range(16))
        msg = bytes(range(n))
        want = int.from_bytes(siphash24.siphash24(msg, key=key).digest(), "little")
        assert lib.siphash24(ctypes.c_char_p(key), ctypes.c_char_p(msg), ctypes.c_size_t(n)) \
            == want


@pytest.mark.parametrize("text,what", [("00" * 15, "16 bytes"), ("zz" * 16, "hexadecimal"),
                                       ("", "16 bytes")])
def test_a_bad_secret_file_says_what_is_wrong(tmp_path, text, what) -> None:
    f = tmp_path / "s.hex"
    f.write_text(text)
    with pytest.raises(ValueError, match=what):
        key.read_secret(f)
    f.write_text("0011 2233 4455 6677\n8899 aabb ccdd eeff\n")
    assert key.read_secret(f) == bytes.fromhex("00112233445566778899aabbccddeeff")


def test_the_a2l_of_a_design_carries_its_plants_units(tmp_path) -> None:
    """--params a design's PARAMS.json: u, u_c, u_min... in the plant's input unit (A^2 for
    the levitated ball), S and Phi in x_n's (m/s), instead of the paper's N; a PARAMS.json
    without meta.units is a one-line error."""
    import subprocess
    import sys

    from host_sim.design.designer import train
    from host_sim.plant import plantfile
    from host_sim.sil import params as params_mod
    elf = REPO / "build" / "host" / "firmware"
    p = tmp_path / "maglev_params.json"
    params_mod.save(train(plantfile.find("maglev")).params, p)
    out = tmp_path / "maglev.a2l"
    proc = subprocess.run([sys.executable, "-m", "host_sim", "a2l", str(elf), "-o", str(out),
                           "--params", str(p)], capture_output=True, text=True, cwd=REPO,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert '/begin COMPU_METHOD CM_A2 "A^2"' in text
    assert "MEASUREMENT u \"command applied" in text and "FLOAT32_IEEE CM_A2 " in text
    assert "CM_N " not in text and 'COMPU_METHOD CM_m_per_s "m/s"' in text
    bare = tmp_path / "bare.json"
    bare.write_text((REPO / "host_sim" / "scenarios" / "paper_params.json").read_text())
    proc = subprocess.run([sys.executable, "-m", "host_sim", "a2l", str(elf), "-o",
                           str(tmp_path / "x.a2l"), "--params", str(bare)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2 and "no meta.units" in proc.stderr
    assert not (tmp_path / "x.a2l").exists()
