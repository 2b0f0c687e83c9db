"""XCP without a bus: the A2L files of both images parse with an independent parser and agree
with the ELF (its symbols and DWARF); the master's seed & key (siphash24) is the firmware's
(C, through ctypes). The A2L against a2ltool and the slave's answers: test_a2l_tools.py."""
from __future__ import annotations

import ctypes
import os

import pytest

from conftest import REPO
from host_sim.xcp import a2l, a2l_write, key

HOST_ELF = REPO / "build" / "host" / "firmware"
TARGET_ELF = REPO / "build" / "target" / "rbfctl.elf"
LIB = REPO / "build" / "host" / "libctl_sil.so"


def _elf_symbol(elf, name: str) -> int:
    from elftools.elf.elffile import ELFFile
    with open(elf, "rb") as fh:
        return ELFFile(fh).get_section_by_name(".symtab").get_symbol_by_name(name)[0][
            "st_value"]


def _offset(elf, path: str) -> int:
    """The DWARF's offset of a member path of app_t ("latest.x[1]")."""
    member, _, index = path.partition("[")
    off, lay = a2l._find_struct(elf, "app_t").member(member)
    return off + (int(index[:-1]) * lay.element.size if index else 0)


@pytest.mark.parametrize("elf", [HOST_ELF, TARGET_ELF], ids=["host", "stm32f4"])
def test_the_a2l_parses_and_matches_the_dwarf(tmp_path, elf) -> None:
    """pya2ldb reads back every MEASUREMENT and CHARACTERISTIC at rbfctl_app's ELF address +
    the DWARF's offset, with its SYMBOL_LINK, type and limits, with units, the fault state's
    verbal table, the EPK and its address, the calibration segment and the XCP_ON_CAN
    block."""
    import pya2l
    import pya2l.model as model
    if not elf.exists():
        pytest.skip(f"{elf} not built (make all / make target)")
    out = tmp_path / "rbfctl.a2l"
    n = a2l_write.write(elf, out, can_id_cmd=0x6A0, can_id_res=0x6A1)
    objs = a2l.objects(elf)
    im = a2l.image(elf)
    assert n == len(objs) > 100
    assert im.base == _elf_symbol(elf, "rbfctl_app") and 0 < im.base < 1 << 32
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
            link = c.symbol_link
        else:
            m = meas[name]
            assert (m.ecu_address.address, m.datatype) == (o.address, o.a2l_type)
            link = m.symbol_link
        assert (link.symbolName, link.offset) == (f"rbfctl_app.{o.path}", 0)
        assert o.address == im.base + _offset(elf, o.path)
    assert meas["epk"].matrix_dim.numbers == [objs["epk"].count] and objs["epk"].size == 48
    assert meas["ticks"].upperLimit == 4294967295 and meas["fault_state"].upperLimit == 2
    assert objs["k_s"].unit == "1/s" and chars["k_s"].conversion == "CM_1_per_s"
    assert [meas[f"x_{i}"].conversion for i in range(4)] == [
        "CM_m", "CM_m_per_s", "CM_m_per_s2", "CM_m_per_s3"]
    units = {cm.name: cm.unit for cm in s.query(model.CompuMethod).all()}
    assert units["CM_m_per_s"] == "m/s" and units["CM_N"] == "N" and units["CM_pct"] == "%"
    vtab = s.query(model.CompuVtab).one()
    assert [(p.inVal, p.outVal) for p in vtab.pairs] == [(0, "RUNNING"), (1, "WAITING"),
                                                           (2, "STALE")]
    mp = s.query(model.ModPar).one()
    assert mp.epk.identifier == im.epk and im.epk.startswith("rbfctl ")
    assert [e.address for e in mp.addr_epk] == [objs["epk"].address] == [im.epk_address]
    assert [(g.name, g.address, g.size) for g in mp.memory_segment] == [
        ("cal", im.cal_address, im.cal_size)]
    raw = " ".join(i.raw for i in s.query(model.IfData).all())
    assert "CAN_ID_MASTER 0x6A0" in raw and "CAN_ID_SLAVE 0x6A1" in raw
    assert "/begin SEGMENT 0 2 0 0 0" in raw and s.query(model.A2ml).count() == 1
    assert objs["theta_f_16"].address == objs["theta_f_0"].address + 16 * 4
    assert a2l.member(elf, "xcp.cfg.secret") > im.base  # outside the table, still addressed


def test_the_event_cycle_is_the_configurations_ts(tmp_path) -> None:
    """The MCU image's A2L takes its Ts from the configuration compiled in (fw_config);
    --params a PARAMS.json's ts_s; --period-us overrides both."""
    import subprocess
    import sys
    if not TARGET_ELF.exists():
        pytest.skip("make target first")
    assert a2l.config_period_s(TARGET_ELF) == pytest.approx(1e-3, rel=1e-6)
    assert a2l.config_period_s(HOST_ELF) is None  # Linux reads its PARAMS.json at start
    params = REPO / "host_sim" / "scenarios" / "paper_params.json"
    runs = {"compiled in": [str(TARGET_ELF)], "params": [str(HOST_ELF), "--params",
                                                         str(params)],
            "override": [str(HOST_ELF), "--params", str(params), "--period-us", "2500"]}
    events = {}
    for what, args in runs.items():
        out = tmp_path / f"{what}.a2l"
        proc = subprocess.run([sys.executable, "-m", "host_sim", "a2l", *args, "-o", str(out)],
                              capture_output=True, text=True, cwd=REPO, timeout=120)
        assert proc.returncode == 0, proc.stderr
        events[what] = next(line.split()[-4:] for line in out.read_text().splitlines()
                            if "/begin EVENT" in line)
    assert events == {"compiled in": ["4", "1", "6", "0"], "params": ["4", "1", "6", "0"],
                      "override": ["4", "25", "5", "0"]}  # 1 x 1 ms; 25 x 100 us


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
    the levitated ball), S and Phi in x_n's (m/s), the states in theirs, instead of the
    paper's N; a PARAMS.json without meta.units (the paper's) keeps the paper's units."""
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
    units = params_mod.load(p)["meta"]["units"]
    objs = a2l.objects(elf, units)
    assert [objs[f"x_{i}"].unit for i in range(2)] == [s["unit"] for s in units["states"]]
    assert objs["x_3"].unit == "" and objs["y_d_1"].unit == objs["x_1"].unit
    paper = tmp_path / "paper.a2l"
    proc = subprocess.run([sys.executable, "-m", "host_sim", "a2l", str(elf), "-o", str(paper),
                           "--params", str(REPO / "host_sim" / "scenarios" /
                                           "paper_params.json")],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert 'COMPU_METHOD CM_N "N"' in paper.read_text()
    proc = subprocess.run([sys.executable, "-m", "host_sim", "a2l", str(elf), "-o",
                           str(tmp_path / "x.a2l"), "--period-us", "0"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2 and "must be positive" in proc.stderr
    assert not (tmp_path / "x.a2l").exists()
