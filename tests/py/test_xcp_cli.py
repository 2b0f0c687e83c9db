"""python -m host_sim xcp against the firmware over the CAN-socket stand-in (tools/canshim:
native speed, in a private network namespace; the pyxcp tests over vcan are tests/hil/
test_xcp.py). list, read, write accepted and refused, page, daq to CSV and JSON, and the
errors a user meets: an unknown name, no secret, a missing bus, no firmware on the bus (one
line after --timeout), a bad --timeout, a bad value or key to write."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO, can_unshare

SHIM = REPO / "build" / "host" / "canshim.so"
HUB = REPO / "build" / "host" / "canshim_hub"
FW = REPO / "build" / "host" / "firmware"
PARAMS = REPO / "host_sim" / "scenarios" / "paper_params.json"




needs_shim = pytest.mark.skipif(not (SHIM.exists() and can_unshare()),
                                reason="needs make all, and root allowed to unshare -n")


def test_list_needs_no_bus_and_names_units() -> None:
    r = subprocess.run([sys.executable, "-m", "host_sim", "xcp", "list"], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    assert any(line.startswith("meas S ") and "m/s" in line for line in lines)
    assert any(line.startswith("cal  k_s ") and "1/s" in line for line in lines)


def test_no_bus_is_a_clear_error() -> None:
    r = subprocess.run([sys.executable, "-m", "host_sim", "xcp", "-c", "nosuchcan0", "read",
                        "S"], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert "nosuchcan0" in r.stderr


def test_a_bad_value_names_the_key_and_what_it_takes() -> None:
    """Checked against the ELF before any bus is opened: no bus named here exists."""
    x = [sys.executable, "-m", "host_sim", "xcp", "-c", "nosuchcan0", "write"]
    for item, said in (("k_s=abc", "k_s=abc: k_s takes a finite number (1/s)"),
                       ("k_s=inf", "k_s=inf: k_s takes a finite number"),
                       ("k_z=3", "no calibration object 'k_z' (did you mean k_s"),
                       ("S=3", "S is a measurement, not a calibration object"),
                       ("k_s", "'k_s': expected NAME=VALUE")):
        r = subprocess.run(x + [item], cwd=REPO, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (item, r.stderr)
        assert r.stderr.splitlines() == [f"host_sim: error: {r.stderr[17:].strip()}"]
        assert said in r.stderr and "nosuchcan0" not in r.stderr, (item, r.stderr)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "abc"])
@pytest.mark.parametrize("where", ["before", "after"])
def test_timeout_must_be_a_positive_number(value: str, where: str) -> None:
    opt = ["--timeout", value]
    args = (opt + ["read", "S"]) if where == "before" else (["read", "S"] + opt)
    r = subprocess.run([sys.executable, "-m", "host_sim", "xcp", "-c", "nosuchcan0", *args],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"argument --timeout: '{value}' is not a positive number of seconds" in r.stderr


NO_FIRMWARE = textwrap.dedent("""
    {hub} >/dev/null & hub=$!
    sleep 0.2
    export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
    for act in "read S" "info" "write k_s=3" "page 1" "daq u" "ping --count 3"; do
        echo "== $act"
        {py} -m host_sim xcp --secret-file {secret} --cmd-id 0x7E0 --res-id 0x7E1 \
            $act --timeout 0.3 2>&1
        echo "rc=$?"
    done
    kill $hub; wait $hub 2>/dev/null
""")


@needs_shim
def test_no_firmware_on_the_bus_is_one_line_per_action(tmp_path) -> None:
    """The stand-in bus with no slave on it: each action waits --timeout for CONNECT and says
    so in one line (no pyxcp traceback, no `c.Transport.timeout` advice), exit status 2."""
    secret = tmp_path / "s.hex"
    secret.write_text("00112233445566778899aabbccddeeff\n")
    sh = NO_FIRMWARE.format(hub=HUB, shim=SHIM, py=sys.executable, secret=secret)
    r = subprocess.run(["unshare", "-n", "sh", "-c", sh], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    blocks = (r.stdout + r.stderr).split("== ")[1:]
    assert len(blocks) == 6, r.stdout + r.stderr
    for b in blocks:
        act, said, rc = b.strip().splitlines()  # exactly one line said
        assert rc == "rc=2", b
        assert said.startswith("host_sim: error: no XCP slave answered CONNECT"), b
        assert "0x7E0/0x7E1" in said and "within 0.3 s" in said and "--timeout" in said, b
        assert "Transport" not in said


SCRIPT = textwrap.dedent("""
    set -u
    {hub} >/dev/null & hub=$!
    sleep 0.2
    export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
    {fw} -c vcan0 --params {params} --lockstep --no-rt --quiet --xcp-secret-file {secret} \\
        --xcp-max-load 100 --duration 60 2>{tmp}/fw.err & fw=$!
    sleep 0.3
    X="{py} -m host_sim xcp --secret-file {secret}"
    step() {{ echo "== $*"; "$@" 2>&1; echo "rc=$?"; }}
    step $X read k_s fault_state epk
    step $X write k_s=31.5
    step $X read k_s cal_applied
    step $X write u_safe=1e5
    step $X write u_safe=1e9
    step $X read no_such_thing
    step $X page 0
    step $X read k_s
    step $X daq ticks u --seconds 1 --csv {tmp}/daq.csv --json {tmp}/daq.json
    step {py} -m host_sim xcp write k_s=3
    step {py} -m host_sim xcp ping --count 50 --json {tmp}/ping.json
    kill -INT $fw; wait $fw; kill $hub; wait $hub 2>/dev/null
""")


@needs_shim
def test_the_command_line_over_the_stand_in(tmp_path) -> None:
    secret = tmp_path / "s.hex"
    secret.write_text("00112233445566778899aabbccddeeff\n")
    sh = SCRIPT.format(hub=HUB, shim=SHIM, fw=FW, params=PARAMS, secret=secret, tmp=tmp_path,
                       py=sys.executable)
    r = subprocess.run(["unshare", "-n", "sh", "-c", sh], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    out = r.stdout + r.stderr
    b = out.split("== ")[1:]  # one block per step, in the script's order
    assert len(b) == 11, out
    assert "k_s = 20 1/s" in b[0] and "fault_state = 1 (WAITING)" in b[0]  # no sample yet
    assert 'epk = "rbfctl ' in b[0] and " linux " in b[0]  # the build identity, as text
    assert "k_s = 31.5: accepted" in b[1] and "rc=0" in b[1]
    assert "k_s = 31.5 1/s" in b[2] and "cal_applied = 1" in b[2]
    assert "refused by the firmware" in b[3] and "rc=2" in b[3]  # over u_max (10 N)
    b.pop(3)
    said = "u_safe=1e9: outside u_safe's range [-1e+06, 1e+06] N (the A2L's limits)"
    assert said in b[3] and "rc=2" in b[3]
    assert "no XCP object 'no_such_thing'" in b[4] and "rc=2" in b[4]
    assert "controller runs on page 0" in b[5]
    assert "k_s = 20 1/s" in b[6]  # the reference page: the configuration's value
    assert "rc=0" in b[7] and "0 records lost" in b[7]
    d = json.loads((tmp_path / "daq.json").read_text())
    assert d["signals"] == ["ticks", "u"] and d["records"] > 0 and d["odts_lost"] == 0
    rows = (tmp_path / "daq.csv").read_text().splitlines()
    assert rows[0] == "t_us,ticks,u" and len(rows) == d["records"] + 1
    assert "no secret" in b[8] and "rc=2" in b[8]
    # ping needs no secret: 50 GET_STATUS answered, the figures in the bench's form
    assert "xcp: command round trip p50 " in b[9] and "(50 GET_STATUS, 0 unanswered;" in b[9]
    assert "over the CAN-socket stand-in" in b[9] and "rc=0" in b[9]
    ping = json.loads((tmp_path / "ping.json").read_text())
    assert len(ping["round_trip_us"]) == 50 and ping["lost"] == 0


def test_a_slave_that_goes_quiet_is_named_with_the_command() -> None:
    """After CONNECT: pyxcp's timeout of a command becomes XcpNoAnswer (status 2) naming it,
    its refusal an XcpError; no bus needed (the Session's command wrapper alone)."""
    from pyxcp.types import XcpResponseError, XcpTimeoutError

    from host_sim.bus.firmware import FirmwareNotAnswering
    from host_sim.xcp import master
    s = master.Session.__new__(master.Session)
    s.where = ("vcan0", 0x7F0, 0x7F1, 0.5)

    def shortUpload(*_: object) -> None:  # noqa: N802 - as pyxcp names it
        raise XcpTimeoutError("Response timed out\nTry: c.Transport.timeout = 1.0")

    def download(*_: object) -> None:
        raise XcpResponseError("ERR_OUT_OF_RANGE")
    with pytest.raises(master.XcpNoAnswer) as e:
        s.call(shortUpload, 4, 0x1000, 0)
    assert isinstance(e.value, FirmwareNotAnswering)
    assert str(e.value).startswith("the XCP slave stopped answering shortUpload on vcan0 "
                                   "(ids 0x7F0/0x7F1) within 0.5 s")
    assert "Transport" not in str(e.value)
    with pytest.raises(master.XcpError, match="ERR_OUT_OF_RANGE"):
        s.call(download, b"")
