"""Frames that are not the XCP slave's reach no part of the master (issue 22: under load a
pytest process running the HIL XCP tests segfaulted in pyxcp's CAN listener during CONNECT).

python-can binds a SocketCAN socket before it sets the socket's kernel filter; a frame that
arrives in between is queued and read. A bus pyxcp opens itself is read with no software
filter, so such a frame was taken for an answer or, with a first byte below 0xFC, for a DAQ
packet, and pyxcp's C++ on-line policy, fed a DAQ packet before setup() had given it a
layout, crashed the process. Two tests:

- the policy alone: a DAQ packet fed before setup() is counted and dropped, not a segfault
  (in a child process, so that a crash fails the test instead of ending pytest);
- over the CAN-socket stand-in, with the kernel filter's window held open for the whole
  session (python-can's filter call replaced by one that sets no kernel filter) while a
  flood of DAQ-looking frames on another id runs: a Session connects, unlocks, sets a DAQ
  list up, reads, and none of the flood reaches the policy.
"""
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
SECRET = "00112233445566778899aabbccddeeff"

needs_shim = pytest.mark.skipif(not (SHIM.exists() and can_unshare()),
                                reason="needs make all, and root allowed to unshare -n")

EARLY = textwrap.dedent("""
    from pyxcp.recorder import FrameCategory
    from host_sim.xcp import a2l, daq, master
    col = daq.DaqCollector([a2l.objects(master.DEFAULT_ELF)[n] for n in ("S", "ticks")],
                              1000)
    for k in range(3):
        col.policy.feed(FrameCategory.DAQ, k, 0, bytes([0x12, 1, 2, 3, 4, 5, 6, 7]))
    print("early", col.early, "records", len(col.rows))
""")


def test_a_daq_packet_before_setup_is_dropped_not_a_crash() -> None:
    r = subprocess.run([sys.executable, "-c", EARLY], cwd=REPO, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])  # -11: the segfault
    assert r.stdout.split() == ["early", "3", "records", "0"]


CLIENT = textwrap.dedent("""
    import json, sys, threading, time
    import can
    from can.interfaces.socketcan import SocketcanBus
    from host_sim.xcp import a2l, daq, master

    flood = can.Bus(interface="socketcan", channel="vcan0")  # before the patch: unfiltered
    # The window, held open: python-can believes the kernel filters (so it does not filter
    # again itself), as it does of the frames queued before its filter call.
    SocketcanBus._apply_filters = lambda self, filters: setattr(self, "_is_filtered", True)
    stop = threading.Event()
    sent = [0]

    def flooding():
        while not stop.is_set():
            try:
                flood.send(can.Message(arbitration_id=0x123, is_extended_id=False,
                                       data=bytes([0x12, sent[0] & 0xFF, 0, 0, 0, 0, 0, 0])))
                sent[0] += 1
            except can.CanError:
                pass
            time.sleep(0.0005)

    th = threading.Thread(target=flooding, daemon=True)
    th.start()
    time.sleep(0.2)
    col = daq.DaqCollector([a2l.objects(master.DEFAULT_ELF)[n] for n in ("S", "ticks")],
                              1000)
    out = {}
    with master.Session("vcan0", secret=bytes.fromhex(sys.argv[1]), policy=col.policy) as s:
        out["id"] = s.master.identifier(1)
        out["left"] = s.unlock()
        col.policy.setup()
        col.policy.start()
        out["controlled"] = s.read("controlled")
        time.sleep(0.3)
        col.policy.stop()
    stop.set()
    th.join()
    out["flood"] = sent[0]
    out["early"] = col.early
    print(json.dumps(out))
""")

SCRIPT = textwrap.dedent("""
    {hub} >/dev/null & hub=$!
    export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
    {fw} -c vcan0 --params {params} --lockstep --no-rt --quiet --xcp-secret-file {secret} \\
        --xcp-max-load 100 --lockstep-timeout-ms 100 --duration 30 2>>{tmp}/fw.err & fw=$!
    sleep 0.3
    {py} {tmp}/client.py {key}; rc=$?
    kill -INT $fw; wait $fw
    kill $hub; wait $hub 2>/dev/null
    exit $rc
""")


@needs_shim
def test_a_flood_on_another_id_in_the_filter_window_reaches_no_policy(tmp_path) -> None:
    secret = tmp_path / "s.hex"
    secret.write_text(SECRET + "\n")
    (tmp_path / "client.py").write_text(CLIENT)
    sh = SCRIPT.format(hub=HUB, shim=SHIM, fw=FW, params=PARAMS, secret=secret, tmp=tmp_path,
                       py=sys.executable, key=SECRET)
    r = subprocess.run(["unshare", "-n", "sh", "-c", sh], cwd=REPO, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:] + (tmp_path / "fw.err").read_text()
    [line] = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    d = json.loads(line)
    assert d["id"] == "rbfctl" and d["left"] == 0
    assert d["controlled"] == 0  # no sample was sent: read from the firmware, not the flood
    assert d["flood"] > 100  # the flood ran through the whole session ...
    assert d["early"] == 0   # ... and none of it was fed to the policy
