"""The seed & key library (tools/seedkey, `make seedkey`): through ctypes, the Linux library
computes the firmware's keys (its own xcp_key, exported by build/host/libctl_sil.so, and the
independent host_sim/xcp/key.py) for random seeds and both resources; every wrong argument
and every missing or malformed secret file is an error code of the ASAM interface, never a
crash; pyxcp's loader takes it; the secret is in no library unless compiled in on request;
and the Windows DLLs (when MinGW-w64 is installed) export the interface undecorated."""
from __future__ import annotations

import ctypes
import logging
import os
import random
import re
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from conftest import BUILD, REPO
from host_sim.xcp.key import key_for, parse_secret

LIB = BUILD / "librbfctl_seedkey.so"
DLL64, DLL32 = BUILD / "rbfctl_seedkey.dll", BUILD / "rbfctl_seedkey32.dll"
FIRMWARE_LIB = BUILD / "libctl_sil.so"  # the firmware objects, xcp.o among them
ENV = "RBFCTL_XCP_SECRET_FILE"
ACK, NOT_AVAILABLE, BAD_SEED_LENGTH, KEY_TOO_SHORT = 0, 1, 2, 3
CALPAG, DAQ = 0x01, 0x04
SEED_LEN = KEY_LEN = 6
SECRET = bytes.fromhex("0f1e2d3c4b5a69788796a5b4c3d2e1f0")
OBJDUMP = shutil.which("x86_64-w64-mingw32-objdump")

U8P = ctypes.POINTER(ctypes.c_uint8)


def bind(path: Path) -> ctypes.CDLL:
    """The library at path with the interface's prototypes (seedkey.h)."""
    lib = ctypes.CDLL(str(path))
    lib.XCP_GetAvailablePrivileges.argtypes = [U8P]
    lib.XCP_GetAvailablePrivileges.restype = ctypes.c_uint32
    lib.XCP_ComputeKeyFromSeed.argtypes = [ctypes.c_uint8, ctypes.c_uint8, U8P, U8P, U8P]
    lib.XCP_ComputeKeyFromSeed.restype = ctypes.c_uint32
    lib.RBFCTL_SeedKeyProblem.argtypes = []
    lib.RBFCTL_SeedKeyProblem.restype = ctypes.c_char_p
    return lib


def compute(lib: ctypes.CDLL, privilege: int, seed: bytes, room: int = 128,
            seed_len: int | None = None) -> tuple[int, int, bytes]:
    """XCP_ComputeKeyFromSeed with a key buffer of room bytes, filled with 0xEE first: the
    result code, *byteLenKey after the call, and the whole buffer."""
    seed_buf = (ctypes.c_uint8 * max(1, len(seed))).from_buffer_copy(seed.ljust(1, b"\0"))
    key_buf = (ctypes.c_uint8 * max(1, room)).from_buffer_copy(b"\xee" * max(1, room))
    n = ctypes.c_uint8(room)
    rc = lib.XCP_ComputeKeyFromSeed(privilege, len(seed) if seed_len is None else seed_len,
                                    seed_buf, ctypes.byref(n), key_buf)
    return int(rc), n.value, bytes(key_buf)


@pytest.fixture(scope="module")
def lib() -> ctypes.CDLL:
    """The Linux library as `make seedkey` builds it (the DLLs too, where MinGW-w64 is)."""
    subprocess.run(["make", "-s", "-C", str(REPO), "seedkey"], check=True,
                   stdout=subprocess.DEVNULL)
    return bind(LIB)


@pytest.fixture(scope="module")
def firmware_key() -> Any:
    """The firmware's own xcp_key (firmware/comm/xcp.c), from the SIL library."""
    fw = ctypes.CDLL(str(FIRMWARE_LIB))
    fn = fw.xcp_key
    fn.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint8, U8P]
    fn.restype = None
    return fn


@pytest.fixture()
def secret_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """SECRET in a secret file that RBFCTL_XCP_SECRET_FILE names."""
    path = tmp_path / "xcp.hex"
    path.write_text(SECRET.hex() + "\n")
    monkeypatch.setenv(ENV, str(path))
    yield path


def test_keys_are_the_firmwares_for_random_seeds(lib: ctypes.CDLL, firmware_key,
                                                 secret_file: Path) -> None:
    rng = random.Random(20240611)
    for _ in range(200):
        seed = bytes(rng.randrange(256) for _ in range(SEED_LEN))
        for resource in (CALPAG, DAQ):
            rc, n, buf = compute(lib, resource, seed)
            assert (rc, n) == (ACK, KEY_LEN)
            assert buf[KEY_LEN:] == b"\xee" * (128 - KEY_LEN)  # nothing beyond the key
            fw = (ctypes.c_uint8 * KEY_LEN)()
            firmware_key(SECRET, seed, resource, fw)
            assert buf[:KEY_LEN] == bytes(fw) == key_for(SECRET, seed, resource), seed.hex()
    # the two resources' keys differ, and so do a seed's and its neighbour's
    assert compute(lib, CALPAG, b"\0" * 6)[2][:6] != compute(lib, DAQ, b"\0" * 6)[2][:6]
    assert compute(lib, CALPAG, b"\0" * 6)[2][:6] != compute(lib, CALPAG, b"\1" + b"\0" * 5)[2][:6]


def test_a_key_buffer_of_exactly_six_bytes_is_enough(lib: ctypes.CDLL, secret_file: Path) -> None:
    rc, n, buf = compute(lib, DAQ, b"abcdef", room=KEY_LEN)
    assert (rc, n, buf) == (ACK, KEY_LEN, key_for(SECRET, b"abcdef", DAQ))


def test_available_privileges(lib: ctypes.CDLL, secret_file: Path,
                              monkeypatch: pytest.MonkeyPatch) -> None:
    p = ctypes.c_uint8(0xAA)
    assert lib.XCP_GetAvailablePrivileges(ctypes.byref(p)) == ACK and p.value == CALPAG | DAQ
    assert lib.RBFCTL_SeedKeyProblem() is None
    monkeypatch.delenv(ENV)
    assert lib.XCP_GetAvailablePrivileges(ctypes.byref(p)) == NOT_AVAILABLE and p.value == 0
    assert lib.XCP_GetAvailablePrivileges(None) == NOT_AVAILABLE


@pytest.mark.parametrize("privilege", [0x00, 0x02, 0x03, 0x05, 0x08, 0x10, 0x20, 0x40, 0xFF])
def test_an_unknown_privilege_is_not_available(lib: ctypes.CDLL, secret_file: Path,
                                               privilege: int) -> None:
    assert compute(lib, privilege, b"abcdef") == (NOT_AVAILABLE, 128, b"\xee" * 128)


@pytest.mark.parametrize("length", [0, 1, 5, 7, 8, 255])
def test_a_wrong_seed_length_is_refused(lib: ctypes.CDLL, secret_file: Path, length: int) -> None:
    seed = bytes(range(length))
    assert compute(lib, CALPAG, seed) == (BAD_SEED_LENGTH, 128, b"\xee" * 128)
    # the length argument is what counts, whatever the buffer holds
    assert compute(lib, CALPAG, b"abcdef", seed_len=length)[0] == BAD_SEED_LENGTH


@pytest.mark.parametrize("room", [0, 1, 5])
def test_a_too_small_key_buffer_is_refused(lib: ctypes.CDLL, secret_file: Path, room: int) -> None:
    assert compute(lib, DAQ, b"abcdef", room=room) == (KEY_TOO_SHORT, room,
                                                       b"\xee" * max(1, room))


def test_null_pointers_are_error_codes(lib: ctypes.CDLL, secret_file: Path) -> None:
    f = lib.XCP_ComputeKeyFromSeed
    seed = (ctypes.c_uint8 * 6)(*b"abcdef")
    key = (ctypes.c_uint8 * 8)()
    n = ctypes.c_uint8(8)
    assert f(CALPAG, 6, None, ctypes.byref(n), key) == BAD_SEED_LENGTH
    assert f(CALPAG, 6, seed, None, key) == KEY_TOO_SHORT
    assert f(CALPAG, 6, seed, ctypes.byref(n), None) == KEY_TOO_SHORT
    assert n.value == 8
    assert f(DAQ, 6, seed, ctypes.byref(n), key) == ACK and n.value == KEY_LEN


SECRET_TEXTS = {
    "one line": SECRET.hex() + "\n",
    "no newline": SECRET.hex(),
    "upper case": SECRET.hex().upper(),
    "spaced": " ".join(f"{b:02x}" for b in SECRET) + "\r\n",
    "split": "\t" + SECRET.hex()[:16] + "\n  " + SECRET.hex()[16:] + "\n\n",
    "digits split within a byte": SECRET.hex()[:3] + " " + SECRET.hex()[3:],
    "empty": "",
    "whitespace only": " \n\t\n",
    "31 digits": SECRET.hex()[:31],
    "33 digits": SECRET.hex() + "0",
    "64 digits": SECRET.hex() * 2,
    "not hexadecimal": "zz" + SECRET.hex()[2:],
    "0x prefix": "0x" + SECRET.hex()[2:],
    "comment": SECRET.hex() + "  # the secret\n",
    "NUL byte": SECRET.hex()[:10] + "\0" + SECRET.hex()[10:],
    "commas": ",".join(f"{b:02x}" for b in SECRET),
}


@pytest.mark.parametrize("name", SECRET_TEXTS)
def test_the_secret_file_parses_as_host_sim_parses_it(lib: ctypes.CDLL, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch,
                                                      name: str) -> None:
    text = SECRET_TEXTS[name]
    path = tmp_path / "xcp.hex"
    path.write_bytes(text.encode("ascii"))
    monkeypatch.setenv(ENV, str(path))
    try:
        parse_secret(text)
        accepted = True
    except ValueError:
        accepted = False
    rc, n, buf = compute(lib, CALPAG, b"abcdef")
    problem = lib.RBFCTL_SeedKeyProblem()
    if accepted:
        assert (rc, n, buf[:KEY_LEN]) == (ACK, KEY_LEN, key_for(SECRET, b"abcdef", CALPAG))
        assert problem is None
    else:
        assert (rc, n, buf) == (NOT_AVAILABLE, 128, b"\xee" * 128)
        assert b"does not hold 32 hexadecimal digits" in problem


def test_a_secret_file_too_big_to_be_one_is_refused(lib: ctypes.CDLL, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """Whitespace is ignored, but not without end: more than 4 KiB is not a secret file (where
    host_sim/xcp/key.py would still read it)."""
    path = tmp_path / "xcp.hex"
    path.write_text(SECRET.hex() + " " * 5000)
    monkeypatch.setenv(ENV, str(path))
    assert compute(lib, DAQ, b"abcdef")[0] == NOT_AVAILABLE
    path.write_text(SECRET.hex() + " " * 4000)
    assert compute(lib, DAQ, b"abcdef")[0] == ACK


@pytest.mark.parametrize("case", ["unset", "empty", "missing file", "directory", "fifo"])
def test_no_secret_file_is_no_privilege(lib: ctypes.CDLL, tmp_path: Path,
                                        monkeypatch: pytest.MonkeyPatch, case: str) -> None:
    """No secret, no key, at once: a FIFO is refused, not opened (that would wait for a
    writer, and the tool's unlock with it)."""
    import os
    os.mkfifo(tmp_path / "fifo")
    if case == "unset":
        monkeypatch.delenv(ENV, raising=False)
    else:
        monkeypatch.setenv(ENV, {"empty": "", "missing file": str(tmp_path / "none.hex"),
                                 "directory": str(tmp_path), "fifo": str(tmp_path / "fifo")}[case])
    assert compute(lib, CALPAG, b"abcdef") == (NOT_AVAILABLE, 128, b"\xee" * 128)
    problem = lib.RBFCTL_SeedKeyProblem()
    assert problem is not None and ENV.encode() in problem
    assert (b"is not set" in problem) == (case in ("unset", "empty"))
    assert (b"cannot be read" in problem) == (case in ("missing file", "directory", "fifo"))


def test_a_changed_secret_file_takes_effect_at_the_next_call(lib: ctypes.CDLL,
                                                             secret_file: Path) -> None:
    other = bytes(range(16))
    assert compute(lib, CALPAG, b"abcdef")[2][:6] == key_for(SECRET, b"abcdef", CALPAG)
    secret_file.write_text(other.hex())
    assert compute(lib, CALPAG, b"abcdef")[2][:6] == key_for(other, b"abcdef", CALPAG)


def test_pyxcps_loader_takes_the_library(lib: ctypes.CDLL, secret_file: Path) -> None:
    """What pyxcp does with c.General.seed_n_key_dll (and ..._same_bit_width = True)."""
    from pyxcp.dllif import getKey
    log = logging.getLogger("test_seedkey")
    assert getKey(log, None, str(LIB), DAQ, b"\x01\x02\x03\x04\x05\x06", True) == (
        ACK, key_for(SECRET, b"\x01\x02\x03\x04\x05\x06", DAQ))
    assert getKey(log, None, str(LIB), 0x10, b"\x01\x02\x03\x04\x05\x06", True)[0] == \
        NOT_AVAILABLE


def test_the_library_exports_the_interface_only(lib: ctypes.CDLL) -> None:
    r = subprocess.run(["nm", "-D", "--defined-only", str(LIB)], capture_output=True,
                       text=True, check=True)
    names = {line.split()[-1] for line in r.stdout.splitlines() if line.strip()}
    assert names == {"XCP_GetAvailablePrivileges", "XCP_ComputeKeyFromSeed",
                     "RBFCTL_SeedKeyProblem"}  # siphash24 stays inside


def test_a_compiled_in_secret_only_on_request(lib: ctypes.CDLL, tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    secret = os.urandom(16)
    (tmp_path / "s.hex").write_text(" ".join(f"{b:02X}" for b in secret) + "\n")
    out = tmp_path / "builtin"
    r = subprocess.run(["make", "-s", "-C", str(REPO), "seedkey",
                        f"SEEDKEY_SECRET={tmp_path / 's.hex'}", f"SEEDKEY_DIR={out}"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "WARNING" in r.stderr and "hold the" in r.stderr and str(out) in r.stderr
    assert (out / "librbfctl_seedkey.so").read_bytes().find(secret) >= 0
    for path in (LIB, DLL64, DLL32):  # the usual ones hold no secret
        assert not path.exists() or path.read_bytes().find(secret) < 0, path
    builtin = bind(out / "librbfctl_seedkey.so")
    monkeypatch.delenv(ENV, raising=False)
    assert compute(builtin, DAQ, b"abcdef")[:2] == (ACK, KEY_LEN)
    assert compute(builtin, DAQ, b"abcdef")[2][:6] == key_for(secret, b"abcdef", DAQ)
    assert builtin.RBFCTL_SeedKeyProblem() is None
    monkeypatch.setenv(ENV, str(tmp_path / "none.hex"))  # the variable is not read
    assert compute(builtin, CALPAG, b"abcdef")[2][:6] == key_for(secret, b"abcdef", CALPAG)
    assert compute(builtin, 0x02, b"abcdef")[0] == NOT_AVAILABLE
    bad = tmp_path / "bad.hex"
    bad.write_text(secret.hex()[:30])
    r = subprocess.run(["make", "-s", "-C", str(REPO), "seedkey", f"SEEDKEY_SECRET={bad}",
                        f"SEEDKEY_DIR={tmp_path / 'bad'}"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode != 0 and "expected 32 hexadecimal digits" in r.stderr


def pe_info(dll: Path) -> tuple[str, list[str], list[str]]:
    """A DLL's PE magic, exported names and imported DLLs, as MinGW's objdump -p lists them."""
    assert OBJDUMP is not None
    text = subprocess.run([OBJDUMP, "-p", str(dll)], capture_output=True, text=True,
                          check=True).stdout
    magic = re.search(r"^Magic\s+\S+\s+\((PE32\+?)\)", text, re.M)
    table = text.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    exports = re.findall(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", table, re.M)
    imports = re.findall(r"DLL Name: (\S+)", text)
    return (magic.group(1) if magic else ""), exports, imports


@pytest.mark.skipif(OBJDUMP is None, reason="MinGW-w64 is not installed (tools/setup.sh "
                    "installs it): no Windows DLL is built, nothing to check")
@pytest.mark.parametrize("dll,compiler,magic", [
    (DLL64, "x86_64-w64-mingw32-gcc", "PE32+"), (DLL32, "i686-w64-mingw32-gcc", "PE32")])
def test_the_windows_dll_exports_the_interface(lib: ctypes.CDLL, dll: Path, compiler: str,
                                               magic: str) -> None:
    """Undecorated names: __cdecl (a __stdcall export of the 32-bit DLL would read
    XCP_ComputeKeyFromSeed@20), and nothing imported but Windows' own C runtime."""
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} is not installed: {dll.name} is not built")
    kind, exports, imports = pe_info(dll)
    assert kind == magic
    assert sorted(exports) == ["RBFCTL_SeedKeyProblem", "XCP_ComputeKeyFromSeed",
                               "XCP_GetAvailablePrivileges"]
    assert {i.lower() for i in imports} <= {"kernel32.dll", "msvcrt.dll"}
