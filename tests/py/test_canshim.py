"""The socket-level CAN stand-in (tools/canshim): frames reach the other sockets, not the
sender; CAN_RAW_FILTER applies; python-can works over it; buses are named and kept apart; the
hub queues what a late reader has not read, keeps the order of sending, filters, and never
writes a sysctl (tools/with-bus itself: test_with_bus.py)."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO, can_unshare

SHIM = REPO / "build" / "host" / "canshim.so"
HUB = REPO / "build" / "host" / "canshim_hub"

pytestmark = pytest.mark.skipif(not (SHIM.exists() and HUB.exists()), reason="needs make all")
def _on_a_hub(body: str, hub_log: str = "/dev/null", before: str = "",
              after: str = "") -> str:
    """A sh script for a private network namespace: `before`, a hub (its output to hub_log),
    body, the hub stopped, `after`; the script exits with body's status. A member started
    before its hub is bound waits for it, so nothing sleeps."""
    return f"{before}{HUB} > {hub_log} & hub=$!; {body}; rc=$?; kill $hub; wait $hub; " \
           f"{after}exit $rc"


needs_ns = pytest.mark.skipif(
    not can_unshare(), reason="needs root allowed to make a network namespace (unshare -n)")

SCRIPT = textwrap.dedent("""
    import socket, struct, can
    F = struct.Struct("=IB3x8s")
    def sock():
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.bind(("vcan0",))
        return s
    a, b = sock(), sock()
    a.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x180, 0x7FF))
    bus = can.Bus(interface="socketcan", channel="vcan0", receive_own_messages=False)
    b.send(F.pack(0x100, 8, bytes(range(8))))
    b.send(F.pack(0x180, 8, bytes(8)))
    fid = F.unpack(a.recv(16))[0]
    print("a got", hex(fid))
    try:
        b.recv(16, socket.MSG_DONTWAIT)
        print("b got its own frame")
    except BlockingIOError:
        print("b got nothing")
    m1, m2 = bus.recv(1.0), bus.recv(1.0)
    print("bus got", hex(m1.arbitration_id), bytes(m1.data).hex(), m1.timestamp > 0,
          hex(m2.arbitration_id))
    bus.send(can.Message(arbitration_id=0x180, data=b"\\x01" * 8, is_extended_id=False))
    print("a got", hex(F.unpack(a.recv(16))[0]))
    bus.shutdown()
""")


@needs_ns
def test_frames_filters_and_python_can_over_the_shim(tmp_path) -> None:
    script = tmp_path / "s.py"
    script.write_text(SCRIPT)
    sh = _on_a_hub(f"LD_PRELOAD={SHIM} timeout 30 {sys.executable} {script}",
                   f"{tmp_path}/hub.log")
    proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "a got 0x180"       # 0x100 did not pass a's filter
    assert lines[1] == "b got nothing"     # a CAN socket does not hear itself
    assert lines[2] == "bus got 0x100 0001020304050607 True 0x180"
    assert lines[3] == "a got 0x180"
    hub = (tmp_path / "hub.log").read_text()
    assert "frames forwarded" in hub


@needs_ns
def test_the_firmware_runs_over_the_shim(tmp_path) -> None:
    """The firmware opens its socket, filters and all, and stops cleanly on SIGINT."""
    params = REPO / "host_sim" / "scenarios" / "paper_params.json"
    fw = REPO / "build" / "host" / "firmware"
    sh = _on_a_hub(f"LD_PRELOAD={SHIM} {fw} -c vcan0 --params {params} --duration 0.3 "
                   "--no-rt")
    proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "ticks" in proc.stderr


@needs_ns
def test_the_firmware_pinned_and_spinning(tmp_path) -> None:
    """--cpu 0 --spin-us 300: the firmware runs on CPU 0 only (its affinity while it runs),
    says both at start-up, and its summary counts the ticks that woke early and
    busy-waited; without --spin-us none do."""
    params = REPO / "host_sim" / "scenarios" / "paper_params.json"
    fw = REPO / "build" / "host" / "firmware"
    out = {}
    for name, extra in (("spin", "--cpu 0 --spin-us 300"), ("plain", "")):
        summary = tmp_path / f"{name}.json"
        sh = _on_a_hub(f"LD_PRELOAD={SHIM} {fw} -c vcan0 --params {params} --duration 1 "
                       f"--no-rt --summary {summary} {extra} & fw=$!; sleep 0.5; "
                       "grep Cpus_allowed_list /proc/$fw/status; wait $fw")
        proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        out[name] = (proc, json.loads(summary.read_text()))
    proc, s = out["spin"]
    assert proc.stdout.split() == ["Cpus_allowed_list:", "0"]
    assert "firmware: on CPU 0 only" in proc.stderr
    assert "busy-waits the last 300 us before each tick" in proc.stderr
    assert s["cpu"] == 0 and s["spin_us"] == 300 and 0 < s["spun"] <= s["periods"]
    proc, s = out["plain"]
    assert s["cpu"] == -1 and s["spin_us"] == 0 and s["spun"] == 0
    assert "on CPU" not in proc.stderr and "busy-waits" not in proc.stderr


@needs_ns
def test_hil_pins_both_processes_and_records_it(tmp_path) -> None:
    """host_sim hil --cpu 0 --spin-us 200 in real time: the run's settings say so, the
    firmware's summary has them, and a CPU this process may not use is a one-line error."""
    py = REPO / ".venv" / "bin" / "python"
    hil = (f"LD_PRELOAD={SHIM} RBFCTL_TRANSPORT=canshim {py} -m host_sim hil --mode realtime "
           f"--steps 300 -q --no-bus-log --out {tmp_path}")
    bad = (f"LD_PRELOAD={SHIM} RBFCTL_TRANSPORT=canshim {py} -m host_sim hil --mode "
           f"realtime --steps 300 -q --out {tmp_path}/bad --cpu 1000")  # with a bus log
    sh = (f"ip link set lo up; {HUB} >/dev/null & hub=$!; sleep 0.2; {hil} --cpu 0 "
          f"--spin-us 200; rc=$?; {bad} 2>{tmp_path}/err; echo bad=$?; "
          "kill $hub; wait $hub; exit $rc")
    proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=120, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "adapt_sw_realtime.json").read_text())
    assert s["plant_rt_settings"]["CPU"] == "plant and firmware on CPU 0 only"
    assert s["plant_rt_settings"]["firmware spin"] == \
        "busy-waits the last 200 us before each tick"
    assert s["firmware"]["cpu"] == 0 and s["firmware"]["spin_us"] == 200
    assert "bad=2" in proc.stdout
    assert "--cpu 1000: not a CPU this process may use" in (tmp_path / "err").read_text()
    # refused before anything starts: no bus recorder was left running, no log begun
    assert not (tmp_path / "bad").exists() or not any((tmp_path / "bad").iterdir())


@needs_ns
def test_hil_exits_5_when_the_plant_leaves_its_region(tmp_path) -> None:
    """A plant file's region is checked on every period of a HIL run: the paper's plant with
    a position region of +-0.2 m (+-0.4 m with the half-width margin) against a 0.5 m
    reference leaves it (exit 5, the JSON says where); with its own +-0.75 m it stays inside
    (exit 0, left_region null)."""
    py = REPO / ".venv" / "bin" / "python"
    text = (REPO / "host_sim" / "plants" / "msd.toml").read_text()
    narrow = text.replace('unit = "m", region = [-0.75, 0.75]', 'unit = "m", region = [-0.2, 0.2]')
    assert narrow != text
    (tmp_path / "narrow.toml").write_text(narrow)
    (tmp_path / "wide.toml").write_text(text)
    scenario = (REPO / "host_sim" / "plants" / "designs" / "msd_scenario.toml").read_text()
    params = REPO / "host_sim" / "plants" / "designs" / "msd_params.json"
    for name in ("narrow", "wide"):
        (tmp_path / f"{name}_sc.toml").write_text(
            scenario.replace('file = "../msd.toml"', f'file = "{name}.toml"')
            .replace('params = "msd_params.json"', f'params = "{params}"'))
    hil = (f"LD_PRELOAD={SHIM} RBFCTL_TRANSPORT=canshim {py} -m host_sim hil --mode lockstep "
           "--case design --steps 300 -q --no-bus-log")
    sh = _on_a_hub(f"{hil} {tmp_path}/narrow_sc.toml --out {tmp_path}/narrow; echo narrow=$?; "
                   f"{hil} {tmp_path}/wide_sc.toml --out {tmp_path}/wide; echo wide=$?",
                   before="ip link set lo up; ")
    proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=180, cwd=REPO)
    assert "narrow=5" in proc.stdout and "wide=0" in proc.stdout, proc.stdout + proc.stderr
    assert ("  PLANT LEFT ITS REGION: x1 (position) = -0.5 outside [-0.2, 0.2] by more than "
            "50 % of its width at t = 0.000 s (period 0)") in proc.stdout
    left = json.loads((tmp_path / "narrow" / "design_lockstep.json").read_text())["left_region"]
    assert left["state"] == "x1" and left["region"] == [-0.2, 0.2] and left["step"] == 0
    assert left["margin"] == 0.5
    assert 0 < left["periods_outside"] <= 300
    wide = json.loads((tmp_path / "wide" / "design_lockstep.json").read_text())
    assert wide["left_region"] is None and wide["steps"] == 300


@needs_ns
def test_a_real_time_run_is_controlled_from_its_first_sample(tmp_path) -> None:
    """The levitated ball (unstable: uncontrolled, it leaves its region in tens of ms) in
    real time over the stand-in: the first period already carries the law's answer to sample
    0, and no period carries the waiting firmware's u_safe (status SAFE without STALE).
    Before the fix the first 100 to 230 periods ran at u = 0: the plant took the waiting
    firmware's echo 0 for sample 0's answer and then ran the SYNCs queued while it locked
    its memory in a burst."""
    py = REPO / ".venv" / "bin" / "python"
    scenario = REPO / "host_sim" / "plants" / "designs" / "maglev_scenario.toml"
    hil = (f"LD_PRELOAD={SHIM} RBFCTL_TRANSPORT=canshim {py} -m host_sim hil {scenario} "
           f"--case design --mode realtime --rate 250 --steps 400 -q --no-bus-log "
           f"--out {tmp_path}")  # 250 Hz: the same run, slowed down, robust to a busy CPU
    sh = _on_a_hub(hil, before="ip link set lo up; ")
    proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=180, cwd=REPO)
    import numpy as np
    data = np.genfromtxt(tmp_path / "design_realtime.csv", delimiter=",", names=True)
    status = data["status"].astype(int)
    waiting = (status & 0x08 != 0) & (status & 0x20 == 0)  # SAFE, not STALE
    assert not np.any(waiting), np.flatnonzero(waiting)[:10]
    assert data["controlled"][0] == 1 and data["u"][0] != 0.0
    summary = json.loads((tmp_path / "design_realtime.json").read_text())
    assert summary["left_region"] is None, summary["left_region"]
    # the run's summary carries the design's names and units (meta.units of its PARAMS.json)
    assert summary["units"]["input"] == {"name": "coil current squared", "unit": "A^2"}
    assert (tmp_path / "design_realtime.png").stat().st_size > 0
    assert proc.returncode == 0, proc.stdout + proc.stderr


@needs_ns
def test_with_canshim_runs_hil_for_your_own_plant(tmp_path) -> None:
    """tools/with-canshim.sh is the one command for HIL where the kernel has no vcan: a
    designed plant's scenario in lockstep, the SIL run number for number; without a command
    it says how to call it (exit 2)."""
    py = REPO / ".venv" / "bin" / "python"
    scenario = REPO / "host_sim" / "plants" / "designs" / "maglev_scenario.toml"
    proc = subprocess.run([str(REPO / "tools" / "with-canshim.sh"), str(py), "-m", "host_sim",
                           "hil", str(scenario), "--case", "design", "--mode", "lockstep",
                           "--steps", "300", "--compare-sil", "-q", "--no-bus-log", "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=180,
                          cwd=REPO)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "measured on: canshim" in proc.stdout
    assert "lockstep vs SIL over 300 steps: max |dx| 0, max |du| 0: identical" in proc.stdout
    bare = subprocess.run([str(REPO / "tools" / "with-canshim.sh")], capture_output=True,
                          text=True, timeout=30)
    assert bare.returncode == 2 and "usage: tools/with-canshim.sh COMMAND" in bare.stderr


# ---- the hub's command line, its queues, its order and filters, named buses ----------------

def _in_ns(sh: str, tmp_path, timeout: float = 60) -> subprocess.CompletedProcess:
    """sh in a fresh network namespace (its net.unix.max_dgram_qlen: the default, 10)."""
    return subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=timeout, cwd=tmp_path)


def test_the_hub_prints_help_and_refuses_unknown_options() -> None:
    """--help prints the usage and exits 0 without starting a hub; an unknown option or a
    bad bus name is one line and exit 2."""
    h = subprocess.run([str(HUB), "--help"], capture_output=True, text=True, timeout=10)
    assert h.returncode == 0 and h.stdout.startswith("usage: canshim_hub [--bus NAME]")
    assert "canshim_hub: ready" not in h.stdout  # it did not start a hub
    for args, what in ((["--frobnicate"], "--frobnicate: unknown option"),
                       (["--bus"], "--bus: unknown option or missing value"),
                       (["--bus", "a/b"], "bus name 'a/b'")):
        r = subprocess.run([str(HUB)] + args, capture_output=True, text=True, timeout=10)
        assert r.returncode == 2, args
        assert r.stderr.startswith("canshim_hub: error: ") and what in r.stderr, r.stderr
        assert len(r.stderr.splitlines()) == 1


LATE = textwrap.dedent("""
    import os, socket, struct, sys, time
    F = struct.Struct("=IB3x8s")
    def sock():
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.bind(("vcan0",))
        return s
    late, talker = sock(), sock()
    n = int(sys.argv[1])
    for i in range(n):
        talker.send(F.pack(0x100, 8, i.to_bytes(8, "little")))
    time.sleep(1.0)  # the burst is all sent before the late member reads any of it
    late.settimeout(2.0)
    got = []
    try:
        while len(got) < n:
            got.append(int.from_bytes(F.unpack(late.recv(16))[2], "little"))
    except socket.timeout:
        pass
    print("got", len(got), "in order" if got == list(range(len(got))) else "out of order")
""")


@needs_ns
def test_a_late_reader_loses_nothing_and_no_sysctl_is_written(tmp_path) -> None:
    """A member that reads a burst of 2,000 frames 1 s late gets all of them, in order, with
    the namespace's default datagram queue of 10; the hub reads and writes no sysctl: the
    queue length is 10 before and after."""
    (tmp_path / "late.py").write_text(LATE)
    q = "cat /proc/sys/net/unix/max_dgram_qlen"
    sh = _on_a_hub(f"LD_PRELOAD={SHIM} timeout 60 {sys.executable} late.py 2000", "hub.log",
                   before=f"{q}; ", after=f"{q}; ")
    proc = _in_ns(sh, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["10", "got 2000 in order", "10"]
    assert "canshim_hub: 2000 frames forwarded, 0 dropped" in (tmp_path / "hub.log").read_text()


TWO_BUSES = textwrap.dedent("""
    import os, socket, struct
    F = struct.Struct("=IB3x8s")
    def sock(bus):
        os.environ["CANSHIM_BUS"] = bus  # read by the shim at bind()
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.bind(("vcan0",))
        s.settimeout(0.5)
        return s
    def heard(s):
        try:
            return hex(F.unpack(s.recv(16))[0])
        except socket.timeout:
            return "nothing"
    a1, a2, b1 = sock("alpha"), sock("alpha"), sock("beta")
    a1.send(F.pack(0x101, 8, bytes(8)))
    print("a2", heard(a2), "b1", heard(b1))
    b1.send(F.pack(0x202, 8, bytes(8)))
    print("a1", heard(a1), "a2", heard(a2))
""")


@needs_ns
def test_two_buses_of_different_names_do_not_mix(tmp_path) -> None:
    """Two hubs, on buses alpha and beta: a frame on alpha reaches alpha's other member and
    not beta's, and beta's frame reaches neither of alpha's; a second hub on alpha is
    refused with exit 3."""
    (tmp_path / "two.py").write_text(TWO_BUSES)
    sh = (f"{HUB} --bus alpha >a.log & a=$!; CANSHIM_BUS=beta {HUB} >b.log & b=$!; "
          "until grep -q ready a.log && grep -q ready b.log; do sleep 0.05; done; "
          f"{HUB} --bus alpha 2>dup.err; echo dup=$?; LD_PRELOAD={SHIM} timeout 30 "
          f"{sys.executable} two.py; kill $a $b; wait $a $b")
    proc = _in_ns(sh, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["dup=3", "a2 0x101 b1 nothing", "a1 nothing a2 nothing"]
    assert "bus alpha already has a hub" in (tmp_path / "dup.err").read_text()
    assert "ready on bus alpha" in (tmp_path / "a.log").read_text()
    assert "ready on bus beta" in (tmp_path / "b.log").read_text()


ORDER_AND_FILTER = textwrap.dedent("""
    import socket, struct, time
    F = struct.Struct("=IB3x8s")
    def sock():
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.bind(("vcan0",))
        return s
    a, b, seen, xcp = sock(), sock(), sock(), sock()
    xcp.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x7F1, 0x7FF))
    for i in range(20000):  # two senders, one after the other, as one process sends
        (a if i % 2 == 0 else b).send(F.pack(0x100 + (i % 2), 8, i.to_bytes(8, "little")))
    a.send(F.pack(0x7F1, 8, bytes(8)))
    time.sleep(1.0)
    seen.settimeout(2.0)
    got = [int.from_bytes(F.unpack(seen.recv(16))[2], "little") for _ in range(2000)]
    print("in the order sent" if got == list(range(2000)) else "reordered")
    xcp.settimeout(2.0)
    print("filtered member got", hex(F.unpack(xcp.recv(16))[0]))
""")


@needs_ns
def test_the_bus_keeps_the_order_of_sending_and_filters_at_the_hub(tmp_path) -> None:
    """Frames sent in turn from two sockets reach a third in the order they were sent (one
    CAN interface has one order, whichever socket sent); a member whose CAN_RAW_FILTER takes
    only 0x7F1 and reads late gets it after 20,000 other frames, which the hub never queued
    for it (the kernel's CAN_RAW filters before a socket's queue too)."""
    (tmp_path / "of.py").write_text(ORDER_AND_FILTER)
    sh = _on_a_hub(f"LD_PRELOAD={SHIM} timeout 60 {sys.executable} of.py", "hub.log")
    proc = _in_ns(sh, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["in the order sent", "filtered member got 0x7f1"]
    # without the hub's filtering, 20,000 frames would have filled the filtered member's ring
    # (8,192) and socket (about 2,700), and its 0x7F1, the last, would have been dropped
    assert "frames forwarded" in (tmp_path / "hub.log").read_text()


@needs_ns
def test_a_member_started_just_before_its_hub_waits_for_it(tmp_path) -> None:
    """A script that starts the hub and at once its members must not lose the race: a
    member whose hub is not bound yet waits for it (up to 2 s) and joins; with no hub at all
    its bind fails, as a missing interface does."""
    join = ('import socket; s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW); '
            's.bind(("vcan0",)); print("joined")')
    sh = (f"LD_PRELOAD={SHIM} {sys.executable} -c '{join}' & m=$!; sleep 0.5; "
          f"{HUB} > hub.log & hub=$!; wait $m; rc=$?; kill $hub; wait $hub; "
          f"LD_PRELOAD={SHIM} {sys.executable} -c '{join}' 2>none.err; echo none=$?; exit $rc")
    proc = _in_ns(sh, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["joined", "none=1"], proc.stdout
    assert "No such device" in (tmp_path / "none.err").read_text()
