"""docs/xcp.md's pyxcp script (the python block of "The master") runs as it stands, nothing
substituted, against the firmware process over the CAN-socket stand-in (tools/canshim, in a
private network namespace, as tests/py/test_xcp_cli.py runs it): it connects, unlocks with the
seed & key, reads S and k_s at the addresses host_sim.xcp.a2l finds in the ELF, and
disconnects. And the seed & key library (tools/seedkey) unlocks the firmware through pyxcp's
own loader, as the paragraph after the script says, or says why not."""
from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import BUILD, HUB, REPO, SHIM, can_unshare

DOC = REPO / "docs" / "xcp.md"
MARKER = "# rbfctl_read.py:"  # the block's first line
FW = BUILD / "firmware"
LIB = BUILD / "librbfctl_seedkey.so"
PARAMS = REPO / "host_sim" / "scenarios" / "paper_params.json"
SECRET_HEX = "00112233445566778899aabbccddeeff\n"

needs_shim = pytest.mark.skipif(not (SHIM.exists() and can_unshare()),
                                reason="needs make all, and root allowed to unshare -n")


def doc_script() -> str:
    """The python block of docs/xcp.md's section "The master", as it stands there."""
    text = DOC.read_text(encoding="utf-8")
    assert "\n## The master\n" in text, "docs/xcp.md has no section 'The master'"
    section = text.split("\n## The master\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"^```python\n(.*?)^```", section, re.S | re.M)
    assert len(blocks) == 1, "The master: expected one python block"
    assert blocks[0].startswith(MARKER), f"The master's python block starts with {MARKER!r}"
    return blocks[0]


HARNESS = textwrap.dedent("""
    set -u
    ip link set lo up 2>/dev/null
    {hub} >/dev/null & hub=$!
    sleep 0.2
    export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
    {fw} -c vcan0 --params {params} --lockstep --no-rt --quiet --xcp-secret-file xcp.hex \\
        --duration 120 2>fw.err & fw=$!
    sleep 0.3
    step() {{ echo "== $1"; shift; "$@" 2>&1; echo "rc=$?"; }}
    {steps}
    kill -INT $fw; wait $fw; kill $hub; wait $hub 2>/dev/null
""")


def over_stand_in(tmp: Path, steps: list[tuple[str, str]]) -> dict[str, str]:
    """Starts the firmware (its secret in tmp/xcp.hex) over the stand-in, runs each step
    (name, shell command) in tmp in order against it, and returns each step's output, which
    ends with its exit status as rc=N."""
    (tmp / "xcp.hex").write_text(SECRET_HEX)
    lines = "\n".join(f"step {name} {cmd}" for name, cmd in steps)
    sh = HARNESS.format(hub=HUB, shim=SHIM, fw=FW, params=PARAMS, steps=lines)
    r = subprocess.run(["unshare", "-n", "sh", "-c", sh], cwd=tmp, capture_output=True,
                       text=True, timeout=300)
    out = r.stdout + r.stderr
    found = dict(b.split("\n", 1) for b in out.split("== ")[1:] if "\n" in b)
    assert [name for name, _ in steps] == list(found), out
    return found


def test_the_doc_script_is_whole_python() -> None:
    compile(doc_script(), str(DOC), "exec")  # a syntax error fails here, with no bus needed


@needs_shim
def test_the_doc_script_runs_as_it_stands(tmp_path: Path) -> None:
    (tmp_path / "rbfctl_read.py").write_text(doc_script())
    out = over_stand_in(tmp_path, [("doc", f"{sys.executable} rbfctl_read.py")])["doc"]
    assert out.rstrip().endswith("rc=0"), out
    assert "Traceback" not in out, out
    assert "locked: nothing" in out, out  # cond_unlock unlocked CAL/PAG and DAQ
    assert re.search(r"^S = \S+ m/s$", out, re.M), out
    assert re.search(r"^k_s = 20 1/s$", out, re.M), out  # the configuration's value: the
    # address is right (host_sim.xcp.a2l reads the ELF the firmware runs from)


DLL_SCRIPT = textwrap.dedent("""
    from types import SimpleNamespace

    from pyxcp.config import General, Transport
    from pyxcp.master import Master
    from traitlets.config import Config

    c = Config()
    c.Transport.layer = "CAN"
    c.Transport.Can.interface, c.Transport.Can.channel = "socketcan", "vcan0"
    c.Transport.Can.can_id_master, c.Transport.Can.can_id_slave = 0x7F0, 0x7F1
    c.General.seed_n_key_dll = {lib!r}
    c.General.seed_n_key_dll_same_bit_width = True
    config = SimpleNamespace(general=General(config=c), transport=Transport(config=c))


    def locked(xcp):
        return sorted(name for name, on in xcp.getCurrentProtectionStatus().items() if on)


    with Master("can", config=config) as xcp:
        xcp.connect()
        print("before:", locked(xcp))
        try:
            xcp.cond_unlock()
        except Exception as e:
            print("refused:", type(e).__name__, e)
        print("after:", locked(xcp))
        xcp.disconnect()
""")


@needs_shim
def test_the_library_unlocks_the_firmware_through_pyxcp(tmp_path: Path) -> None:
    (tmp_path / "dll.py").write_text(DLL_SCRIPT.format(lib=str(LIB)))
    py = sys.executable
    out = over_stand_in(tmp_path, [
        ("no-secret", f"env -u RBFCTL_XCP_SECRET_FILE {py} dll.py"),
        ("secret", f"env RBFCTL_XCP_SECRET_FILE={tmp_path / 'xcp.hex'} {py} dll.py"),
    ])
    assert "before: ['calpag', 'daq']" in out["no-secret"]
    assert "refused: DllError" in out["no-secret"]  # pyxcp's SeedNKeyError
    assert "ERR_PRIVILEGE_NOT_AVAILABLE" in out["no-secret"]
    assert "after: ['calpag', 'daq']" in out["no-secret"]
    assert "before: ['calpag', 'daq']" in out["secret"]
    assert "refused" not in out["secret"] and "after: []" in out["secret"], out["secret"]
    assert all(o.rstrip().endswith("rc=0") for o in out.values()), out
