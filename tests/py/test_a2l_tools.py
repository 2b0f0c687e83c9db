"""The A2L files against a2ltool (pinned in requirements.txt) and the slave they describe:
strict checks, the IF_DATA typed by the file's A2ML and by a2ltool's own, an address update
from the ELF that keeps every object; the access table and the A2L cover the same bytes;
any period as an event cycle; the firmware's own answers (CONNECT, the DAQ processor and
resolution, the commands, the EPK, the pages) over the CAN-socket stand-in, against the A2L.
"""
from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import HUB, REPO, SHIM, can_unshare
from conftest import PAPER_PARAMS as PARAMS
from host_sim.xcp import a2l, a2l_write, a2l_xcp

HOST_ELF = REPO / "build" / "host" / "firmware"
TARGET_ELF = REPO / "build" / "target" / "rbfctl.elf"
A2LTOOL = Path(sys.executable).parent / "a2ltool"
IMAGES = pytest.mark.parametrize("elf", [HOST_ELF, TARGET_ELF], ids=["host", "stm32f4"])


def a2ltool(*args: str | Path) -> subprocess.CompletedProcess:
    """Run a2ltool; its output in stdout."""
    assert A2LTOOL.exists(), "a2ltool missing: pip install -r requirements.txt"
    return subprocess.run([str(A2LTOOL), *map(str, args)], capture_output=True, text=True,
                          timeout=120)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[Path, Path]:
    """Each built image's A2L, as make writes it (paper Ts)."""
    out = {}
    for elf in (HOST_ELF, TARGET_ELF):
        if elf.exists():
            out[elf] = tmp_path_factory.mktemp("a2l") / "rbfctl.a2l"
            a2l_write.write(elf, out[elf], period_s=1e-3)
    return out


def _file(files: dict[Path, Path], elf: Path) -> Path:
    if elf not in files:
        pytest.skip(f"{elf} not built (make all / make target)")
    return files[elf]


def tokens(text: str) -> list[str]:
    """The A2L's tokens: words and quoted strings (comments dropped, quotes kept off)."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return shlex.split(text, posix=True)


def block(text: str, name: str, nth: int = 0) -> list[str]:
    """The tokens of the nth /begin name ... /end name block (nesting counted)."""
    t, found = tokens(text), 0
    for i in range(len(t) - 1):
        if t[i] == "/begin" and t[i + 1] == name:
            if found == nth:
                depth = 0
                for j in range(i, len(t) - 1):
                    if t[j] in ("/begin", "/end") and t[j + 1] == name:
                        depth += 1 if t[j] == "/begin" else -1
                        if depth == 0:
                            return t[i + 2:j]
            found += 1
    raise AssertionError(f"no /begin {name} #{nth}")


def norm(toks: list[str]) -> list[str | int]:
    """Tokens with integers as numbers (0x0100 and 0x100 alike)."""
    return [int(t, 0) if re.fullmatch(r"-?(0x[0-9A-Fa-f]+|\d+)", t) else t for t in toks]


SIZES = {"UBYTE": 1, "SBYTE": 1, "UWORD": 2, "SWORD": 2, "ULONG": 4, "SLONG": 4, "A_UINT64": 8,
         "A_INT64": 8, "FLOAT32_IEEE": 4, "FLOAT64_IEEE": 8}


def objects_of(text: str) -> dict[str, tuple[int, int, bool]]:
    """Every MEASUREMENT and CHARACTERISTIC of an A2L text: (address, bytes, calibration)."""
    body = re.sub(r"/begin A2ML.*?/end A2ML", "", text, flags=re.S)
    out = {}
    for kind, name, rest in re.findall(r"/begin (MEASUREMENT|CHARACTERISTIC)\s+(\S+)\s+"
                                       r'"(?:[^"\\]|\\.)*"(.*?)/end \1', body, flags=re.S):
        words = rest.split()
        dim = int(words[words.index("MATRIX_DIM") + 1]) if "MATRIX_DIM" in words else 1
        if kind == "CHARACTERISTIC":  # VALUE address RL_<type> ...
            out[name] = (int(words[1], 0), SIZES[words[2][3:]], True)
        else:
            out[name] = (int(words[words.index("ECU_ADDRESS") + 1], 0), SIZES[words[0]] * dim,
                         False)
    return out


@pytest.mark.parametrize("period_s,want", [
    (1e-6, (1, 3)), (40e-3, (4, 7)), (1e-3, (1, 6)), (100e-6, (1, 5)), (0.5, (5, 8)),
    (250e-6, (25, 4)), (2.5e-3, (25, 5)), (4e-3, (4, 6)), (10e-3, (1, 7)), (255.0, (255, 9)),
    (float.fromhex("0x1.0624dep-10"), (1, 6)),  # 1 ms as a float32: 0.0010000000475 s
    (1e-9, (1, 0)), (255e-9, (255, 0)), (1.5, (15, 8)), (300e-6, (3, 5)),
    (1 / 3000, (33, 4)), (256e-9, (26, 1)), (1.23456e-3, (123, 4)),  # no unit holds these
])
def test_an_event_cycle_fits_a_uchar_with_its_unit(period_s, want) -> None:
    """Any control period as EVENT's (TIME_CYCLE, TIME_UNIT): a uchar cycle and the unit's
    code, exact where a unit holds it, else the finest unit that fits (333.3 us: 33 x 10
    us)."""
    got = a2l_xcp.event_cycle(period_s)
    assert got == want and 1 <= got[0] <= 255
    exact = round(a2l_xcp.event_period_s(*got) * 1e9) == round(period_s * 1e9)
    assert exact == (period_s not in (1 / 3000, 256e-9, 1.23456e-3))


def test_every_period_encodes_within_two_percent() -> None:
    """From 1 us to 100 s in small steps: the cycle fits, and the period is within 2 % (a
    count of at least 26 of the finest unit that fits)."""
    p = 1e-6
    while p < 100.0:
        cycle, unit = a2l_xcp.event_cycle(p)
        assert 1 <= cycle <= 255 and 0 <= unit <= 9
        assert abs(a2l_xcp.event_period_s(cycle, unit) - p) <= 0.02 * p
        p *= 1.0137
    for bad in (0.0, -1e-3, 256.0, float("nan")):
        with pytest.raises((ValueError, OverflowError)):
            a2l_xcp.event_cycle(bad)


@IMAGES
def test_a2ltool_checks_the_file_in_strict_mode(files, elf) -> None:
    """--check --strict: identifiers, limits, references, formats; no problem."""
    r = a2ltool(_file(files, elf), "--check", "--strict")
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr


@IMAGES
def test_the_if_data_is_typed_by_the_files_a2ml_and_by_a2ltools(files, elf, tmp_path) -> None:
    """Both IF_DATA XCP blocks (the module's, the calibration segment's) parse by the A2ML
    in the file, and by a2ltool's own XCP A2ML once the file's is removed: --ifdata-cleanup
    keeps them, --show-xcp reads the CAN ids."""
    src = _file(files, elf)
    text = src.read_text()
    assert text.count("/begin IF_DATA XCP") == 2 and "/begin A2ML" in text
    bare = tmp_path / "bare.a2l"
    bare.write_text(re.sub(r"    /begin A2ML.*?/end A2ML\n", "", text, flags=re.S))
    for f in (src, bare):
        out = tmp_path / f"clean_{f.name}"
        r = a2ltool(f, "--ifdata-cleanup", "-o", out)
        assert r.returncode == 0, r.stderr
        assert out.read_text().count("/begin IF_DATA XCP") == 2, f
        r = a2ltool(f, "--show-xcp")
        assert "not valid" not in r.stdout and "CAN id master: 0x7F0" in r.stdout, r.stdout
        assert "CAN id slave: 0x7F1" in r.stdout and "1000 kbps" in r.stdout


@IMAGES
def test_a2ltool_update_keeps_every_object_where_it_was(files, elf, tmp_path) -> None:
    """--update ADDRESSES --update-mode STRICT with the image's ELF: every object found by its
    SYMBOL_LINK, none removed or moved, the types as the DWARF has them; the file still
    passes --check --strict and keeps its IF_DATA, EPK and segment."""
    src = _file(files, elf)
    out = tmp_path / "updated.a2l"
    r = a2ltool(src, "--elffile", elf, "--update", "ADDRESSES", "--update-mode", "STRICT",
                "-o", out)
    assert r.returncode == 0, r.stdout + r.stderr
    before, after = objects_of(src.read_text()), objects_of(out.read_text())
    assert len(before) == len(a2l.objects(elf)) > 100
    assert after == before
    r = a2ltool(out, "--check", "--strict")
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr
    new = out.read_text()
    for blk in ("PROTOCOL_LAYER", "DAQ", "SEGMENT", "XCP_ON_CAN", "MOD_PAR"):
        assert norm(block(new, blk)) == norm(block(src.read_text(), blk)), blk


@IMAGES
def test_the_access_table_and_the_a2l_cover_the_same_bytes(files, elf) -> None:
    """Every byte the firmware's access table (app_xcp_objects, read from the image) lets XCP
    read or calibrate is in exactly one object of the A2L file, and every object's bytes are
    in the table: CHARACTERISTICs in its calibration entry, MEASUREMENTs in read entries."""
    objs, im = objects_of(_file(files, elf).read_text()), a2l.image(elf)
    assert im.table, f"{elf}: no access table exported"
    table = {acc: {b for off, size, a in im.table if a & acc
                   for b in range(im.base + off, im.base + off + size)}
             for acc in (a2l.ACCESS_READ, a2l.ACCESS_CAL)}
    owner: dict[int, str] = {}
    for name, (addr, size, cal) in objs.items():
        for b in range(addr, addr + size):
            assert b not in owner, f"{name} overlaps {owner[b]}"
            owner[b] = name
        assert set(range(addr, addr + size)) <= table[a2l.ACCESS_CAL if cal else a2l.ACCESS_READ]
    missing = sorted((table[a2l.ACCESS_READ] | table[a2l.ACCESS_CAL]) - set(owner))
    assert not missing, f"{len(missing)} table bytes in no A2L object, from 0x{missing[0]:X}"
    assert table[a2l.ACCESS_CAL] == set(range(im.cal_address, im.cal_address + im.cal_size))


@IMAGES
def test_mod_par_names_the_epk_and_the_calibration_pages(files, elf) -> None:
    """EPK: the image's rbfctl_epk, at ADDR_EPK = rbfctl_app.epk; one MEMORY_SEGMENT, the
    calibration region, with segment 0's two pages: 0 reference read-only, 1 working."""
    text = _file(files, elf).read_text()
    im = a2l.image(elf)
    mp = block(text, "MOD_PAR")
    assert im.epk and im.epk.startswith("rbfctl ")
    assert mp[mp.index("EPK") + 1] == im.epk
    assert int(mp[mp.index("ADDR_EPK") + 1], 0) == im.epk_address == a2l.member(elf, "epk")
    seg = block(text, "MEMORY_SEGMENT")
    assert seg[:5] == ["cal", seg[1], "DATA", "RAM", "INTERN"]
    assert (int(seg[5], 0), int(seg[6], 0)) == (im.cal_address, im.cal_size)
    assert block(text, "SEGMENT")[:5] == ["0", "2", "0", "0", "0"]
    assert block(text, "PAGE", 0)[:4] == ["0", "ECU_ACCESS_DONT_CARE",
                                          "XCP_READ_ACCESS_DONT_CARE",
                                          "XCP_WRITE_ACCESS_NOT_ALLOWED"]
    assert block(text, "PAGE", 1) == ["1", "ECU_ACCESS_DONT_CARE", "XCP_READ_ACCESS_DONT_CARE",
                                      "XCP_WRITE_ACCESS_DONT_CARE", "INIT_SEGMENT", "0"]
    pl = block(text, "PROTOCOL_LAYER")
    assert pl[pl.index("SEED_AND_KEY_EXTERNAL_FUNCTION") + 1] == "rbfctl_seedkey.dll"


def test_units_formats_and_limits_are_exact(files) -> None:
    """x1..x4 carry the DBC's units; every format has a width; integer limits are written
    as integers (a ULONG's upper limit is 4294967295, not 4.29497e+09)."""
    text = _file(files, HOST_ELF).read_text()
    objs = a2l.objects(HOST_ELF)
    assert [objs[f"x_{i}"].unit for i in range(4)] == ["m", "m/s", "m/s^2", "m/s^3"]
    assert re.search(r"MEASUREMENT x_2 .* FLOAT32_IEEE CM_m_per_s2 ", text)
    for fmt in re.findall(r'(?:IDENTICAL|TAB_VERB) "(%[^"]*)"', text):
        assert re.fullmatch(r"%\d+\.\d+", fmt), fmt
    for m in re.finditer(r"/begin MEASUREMENT (\S+) \"(?:[^\"\\]|\\.)*\" (\w+) \S+ 0 0 (\S+) (\S+)",
                         text):
        name, typ, lo, hi = m.groups()
        if typ == "ULONG" and name != "fault_state":  # the state: its values' range
            assert (lo, hi) == ("0", "4294967295"), name
        if typ not in ("FLOAT32_IEEE", "FLOAT64_IEEE"):
            assert re.fullmatch(r"-?\d+", lo) and re.fullmatch(r"-?\d+", hi), name


PROBE = textwrap.dedent("""
    import json, struct, sys
    import can
    sys.path.insert(0, {repo!r})
    from host_sim.xcp.key import key_for
    cmd_id, res_id, secret = 0x7F0, 0x7F1, bytes.fromhex({secret!r})
    bus = can.Bus(interface="socketcan", channel="vcan0",
                  can_filters=[{{"can_id": res_id, "can_mask": 0x7FF}}])
    def ask(*data):
        bus.send(can.Message(arbitration_id=cmd_id, data=bytes(data).ljust(8, b"\\0"),
                             is_extended_id=False))
        m = bus.recv(2.0)
        return None if m is None else bytes(m.data).hex()
    out = {{"connect": ask(0xFF, 0), "comm_mode": ask(0xFB), "daq_proc": ask(0xDA),
            "daq_res": ask(0xD9), "codes": {{}}}}
    for code in range(0xC0, 0x100):  # DISCONNECT (0xFE) ends it, CONNECT (0xFF) starts again
        out["codes"][code] = ask(code)
    def read(addr, n):  # SHORT_UPLOADs of 7 bytes at most
        r = [bytes.fromhex(ask(0xF4, min(7, n - k), 0, 0, *struct.pack("<I", addr + k)))
             for k in range(0, n, 7)]
        assert all(x[0] == 0xFF for x in r), r
        return b"".join(x[1:1 + min(7, n - 7 * i)] for i, x in enumerate(r))
    out["epk"] = read({epk_addr}, {epk_len}).hex()
    out["k_s"] = struct.unpack("<f", read({k_s_addr}, 4))[0]
    seed = bytes.fromhex(ask(0xF8, 0, 1))
    key = key_for(secret, seed[2:2 + seed[1]], 1)
    out["unlock"] = ask(0xF7, len(key), *key)
    out["pages"] = {{"ecu": ask(0xEA, 1, 0), "xcp": ask(0xEA, 2, 0),
                     "to0": ask(0xEB, 0x02, 0, 0), "write0": ask(0xF6, 0, 0, 0,
                     *struct.pack("<I", {k_s_addr})) and ask(0xF0, 4, 0, 0, 0xA0, 0x41),
                     "page2": ask(0xEB, 0x03, 0, 2), "seg1": ask(0xEB, 0x03, 1, 0),
                     "to1": ask(0xEB, 0x03, 0, 1)}}
    print(json.dumps(out))
""")

SCRIPT = textwrap.dedent("""
    set -u
    {hub} >/dev/null & hub=$!
    sleep 0.2
    export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
    {fw} -c vcan0 --params {params} --lockstep --no-rt --quiet --xcp-secret-file {secret} \\
        --duration 60 2>{tmp}/fw.err & fw=$!
    sleep 0.3
    {py} {tmp}/probe.py; rc=$?
    kill -INT $fw; wait $fw; kill $hub; wait $hub 2>/dev/null
    exit $rc
""")

# XCP command codes (ASAM MCD-1 XCP), the ones the A2L may name
CODES = {"CONNECT": 0xFF, "DISCONNECT": 0xFE, "GET_STATUS": 0xFD, "SYNCH": 0xFC,
         "GET_COMM_MODE_INFO": 0xFB, "GET_ID": 0xFA, "SET_REQUEST": 0xF9, "GET_SEED": 0xF8,
         "UNLOCK": 0xF7, "SET_MTA": 0xF6, "UPLOAD": 0xF5, "SHORT_UPLOAD": 0xF4,
         "BUILD_CHECKSUM": 0xF3, "DOWNLOAD": 0xF0, "SET_CAL_PAGE": 0xEB, "GET_CAL_PAGE": 0xEA,
         "SET_DAQ_PTR": 0xE2, "WRITE_DAQ": 0xE1, "SET_DAQ_LIST_MODE": 0xE0,
         "START_STOP_DAQ_LIST": 0xDE, "START_STOP_SYNCH": 0xDD, "GET_DAQ_CLOCK": 0xDC,
         "GET_DAQ_PROCESSOR_INFO": 0xDA, "GET_DAQ_RESOLUTION_INFO": 0xD9, "FREE_DAQ": 0xD6,
         "ALLOC_DAQ": 0xD5, "ALLOC_ODT": 0xD4, "ALLOC_ODT_ENTRY": 0xD3}
ERR_CMD_UNKNOWN, ERR_WRITE_PROTECTED, ERR_PAGE_NOT_VALID, ERR_SEGMENT_NOT_VALID = (
    0x20, 0x23, 0x26, 0x28)


def _slave_answers(tmp_path: Path, text: str) -> dict:
    """The firmware's answers (build/host/firmware over the stand-in, lockstep, no plant)."""
    secret = "00112233445566778899aabbccddeeff"
    (tmp_path / "s.hex").write_text(secret + "\n")
    objs = a2l.objects(HOST_ELF)
    mp = block(text, "MOD_PAR")
    (tmp_path / "probe.py").write_text(PROBE.format(
        repo=str(REPO), secret=secret, epk_addr=int(mp[mp.index("ADDR_EPK") + 1], 0),
        epk_len=objs["epk"].size, k_s_addr=objects_of(text)["k_s"][0]))
    sh = SCRIPT.format(hub=HUB, shim=SHIM, fw=HOST_ELF, params=PARAMS, secret=tmp_path / "s.hex",
                       tmp=tmp_path, py=sys.executable)
    r = subprocess.run(["unshare", "-n", "sh", "-c", sh], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr + (tmp_path / "fw.err").read_text()
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not (SHIM.exists() and can_unshare()),
                    reason="needs make all, and root allowed to unshare -n")
def test_the_a2l_says_what_the_slave_answers(tmp_path) -> None:
    """The A2L `make` writes (--params: the Ts the firmware runs) against the firmware's own
    answers: CONNECT's resources, comm mode, MAX_CTO/DTO and versions; GET_COMM_MODE_INFO;
    GET_DAQ_PROCESSOR_INFO's properties, MAX_DAQ, events, MIN_DAQ and key byte;
    GET_DAQ_RESOLUTION_INFO's granularity, ODT entry size and timestamp mode; exactly the
    OPTIONAL_CMDs answered (any other code ERR_CMD_UNKNOWN); the EPK at ADDR_EPK; a value
    at its A2L address; the pages (page 0 write-protected, no page 2, no segment 1)."""
    out = tmp_path / "rbfctl.a2l"
    r = subprocess.run([sys.executable, "-m", "host_sim", "a2l", str(HOST_ELF), "-o", str(out),
                        "--params", str(PARAMS)], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and "the event every 1 x 1ms" in r.stdout, r.stderr
    text = out.read_text()
    got = _slave_answers(tmp_path, text)
    pl, daq, can_blk = block(text, "PROTOCOL_LAYER"), block(text, "DAQ"), block(text, "XCP_ON_CAN")
    ts = block(text, "TIMESTAMP_SUPPORTED")
    # CONNECT: ff RESOURCE COMM_MODE_BASIC MAX_CTO MAX_DTO(2) PROTOCOL TRANSPORT
    c = bytes.fromhex(got["connect"])
    assert c == bytes.fromhex("ff0580080800" + "0101")
    has = [("/begin PAG" in text and "/begin SEGMENT" in text, 0x01),
           ("/begin DAQ " in text, 0x04), ("/begin STIM" in text, 0x08),
           ("/begin PGM" in text, 0x10)]
    assert c[1] == sum(bit for present, bit in has if present)
    assert c[2] & 0x01 == (pl[10] == "BYTE_ORDER_MSB_FIRST")
    assert (c[2] >> 1) & 0x03 == {"ADDRESS_GRANULARITY_BYTE": 0, "ADDRESS_GRANULARITY_WORD": 1,
                                  "ADDRESS_GRANULARITY_DWORD": 2}[pl[11]]
    assert bool(c[2] & 0x40) == ("SLAVE" in pl)  # slave block mode
    assert bool(c[2] & 0x80) == ("GET_COMM_MODE_INFO" in pl)
    assert (c[3], int.from_bytes(c[4:6], "little")) == (int(pl[8]), int(pl[9]))
    assert (c[6], c[7]) == (int(pl[0], 0) >> 8, int(can_blk[0], 0) >> 8)
    # GET_COMM_MODE_INFO: no master block mode, no interleaving
    assert bytes.fromhex(got["comm_mode"])[2] == 0 and "COMMUNICATION_MODE_SUPPORTED" not in pl
    # GET_DAQ_PROCESSOR_INFO: ff PROPERTIES MAX_DAQ(2) MAX_EVENT(2) MIN_DAQ DAQ_KEY
    p = bytes.fromhex(got["daq_proc"])
    props = ((daq[0] == "DYNAMIC") | ("PRESCALER_SUPPORTED" in daq) << 1
             | ("RESUME_SUPPORTED" in daq) << 2 | ("BIT_STIM_SUPPORTED" in daq) << 3
             | ("TIMESTAMP_SUPPORTED" in daq) << 4 | ("PID_OFF_SUPPORTED" in daq) << 5
             | {"NO_OVERLOAD_INDICATION": 0, "OVERLOAD_INDICATION_PID": 1,
                "OVERLOAD_INDICATION_EVENT": 2}[daq[9]] << 6)
    assert p[1] == props == 0x13
    assert int.from_bytes(p[2:4], "little") == int(daq[1]) == 4
    assert int.from_bytes(p[4:6], "little") == int(daq[2]) == text.count("/begin EVENT")
    assert p[6] == int(daq[3])
    key = ({"OPTIMISATION_TYPE_DEFAULT": 0}[daq[4]]
           | {"ADDRESS_EXTENSION_FREE": 0, "ADDRESS_EXTENSION_ODT": 1,
              "ADDRESS_EXTENSION_DAQ": 3}[daq[5]] << 4
           | {"IDENTIFICATION_FIELD_TYPE_ABSOLUTE": 0}[daq[6]] << 6)
    assert p[7] == key
    # GET_DAQ_RESOLUTION_INFO: ff GRAN_DAQ MAX_ODT_ENTRY_DAQ GRAN_STIM MAX_STIM TS_MODE TICKS(2)
    q = bytes.fromhex(got["daq_res"])
    assert q[1] == {"GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE": 1}[daq[7]] and q[2] == int(daq[8])
    assert q[4] == 0 and "/begin STIM" not in text  # no STIM
    assert q[5] & 0x07 == {"SIZE_BYTE": 1, "SIZE_WORD": 2, "SIZE_DWORD": 4}[ts[1]]
    assert bool(q[5] & 0x08) == ("TIMESTAMP_FIXED" in ts)
    assert q[5] >> 4 == {"UNIT_1NS": 0, "UNIT_10NS": 1, "UNIT_100NS": 2, "UNIT_1US": 3}[ts[2]]
    assert int.from_bytes(q[6:8], "little") == int(ts[0]) and q[5] == 0x34
    # the event: the Ts the firmware runs (PARAMS.json's ts_s)
    ev = block(text, "EVENT")
    assert ev[:4] == ["control period", "ctl", "0", "DAQ"]
    assert a2l_xcp.event_period_s(int(ev[5]), int(ev[6])) == pytest.approx(
        json.loads(PARAMS.read_text())["ts_s"], rel=1e-9)
    # the command set
    answered = {int(k) for k, v in got["codes"].items()
                if v is not None and bytes.fromhex(v)[:2] != bytes([0xFE, ERR_CMD_UNKNOWN])}
    named = [pl[i + 1] for i, t in enumerate(pl) if t == "OPTIONAL_CMD"]
    assert answered == {CODES[n] for n in named} | {0xFF, 0xFE, 0xFD, 0xFC}
    # the EPK at ADDR_EPK, NUL-padded; k_s at its address
    mp = block(text, "MOD_PAR")
    epk = mp[mp.index("EPK") + 1].encode()
    assert bytes.fromhex(got["epk"]) == epk.ljust(len(bytes.fromhex(got["epk"])), b"\0")
    assert got["k_s"] == json.loads(PARAMS.read_text())["k_s"]
    # the pages: both on the working page, page 0 read-only, one segment of two pages
    assert got["unlock"].startswith("ff")
    pg = {k: bytes.fromhex(v) for k, v in got["pages"].items()}
    assert pg["ecu"][3] == pg["xcp"][3] == 1 and pg["to0"][0] == 0xFF
    assert pg["write0"][:2] == bytes([0xFE, ERR_WRITE_PROTECTED])
    assert pg["page2"][:2] == bytes([0xFE, ERR_PAGE_NOT_VALID])
    assert pg["seg1"][:2] == bytes([0xFE, ERR_SEGMENT_NOT_VALID])
    assert pg["to1"][0] == 0xFF and block(text, "PAG") == ["1"]
