"""The XCP slave's defences over the bus: the Linux firmware process, raw frames from
python-can over the CAN-socket stand-in (tools/canshim, in a private network namespace), one
check per defect an outside review found (the frame-by-frame cmocka tests are
tests/c/test_xcp.c, test_xcp_daq.c and test_app_xcp.c):

- a timestamped first ODT has room for 3 data bytes whatever the order of the commands;
- a command shorter than its layout is ERR_CMD_SYNTAX and does nothing;
- an unimplemented command is ERR_CMD_UNKNOWN, locked or not;
- the lock-out after a wrong key is time, not samples: a flood of samples does not end it;
- the seeds of two starts differ, in lockstep with the same samples;
- in real time an answer leaves before the next tick's frames, not with them.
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

needs_shim = pytest.mark.skipif(not (SHIM.exists() and can_unshare()),
                                reason="needs make all, and root allowed to unshare -n")

# Run inside the namespace, with the firmware up; prints one JSON object.
CLIENT = textwrap.dedent('''
    import json, struct, sys, time
    import can
    from host_sim.bus.protocol import sample_frames
    CMD, RES = 0x7F0, 0x7F1
    bus = can.Bus(interface="socketcan", channel="vcan0")

    def ask(*data, timeout=1.0):
        bus.send(can.Message(arbitration_id=CMD, data=bytes(data), is_extended_id=False))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = bus.recv(timeout=max(0.0, end - time.monotonic()))
            if m is not None and m.arbitration_id == RES and m.data[0] in (0xFF, 0xFE):
                return list(m.data)
        return None

    def lockstep_sample(k, x=(0.0, 0.0)):
        """Sample k of a plant in state x (at rest), then its FW_ACTUATOR (0x180): one
        lockstep period; the command u."""
        for f in sample_frames(k & 0xFF, 1000 * (k + 1), list(x)):
            bus.send(f)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            m = bus.recv(timeout=max(0.0, end - time.monotonic()))
            if m is not None and m.arbitration_id == 0x180:
                return struct.unpack_from("<f", bytes(m.data), 2)[0]
        raise SystemExit(f"no FW_ACTUATOR for sample {k}")

    out = {}
    mode = sys.argv[1]
    ask(0xFF, 0x00)
    if mode == "defects":
        from host_sim.xcp import a2l
        s_addr = a2l.objects(sys.argv[2])["S"].address
        out["set_mta"] = ask(0xF6, 0, 0, 0, *s_addr.to_bytes(4, "little"))
        out["short_set_mta"] = ask(0xF6, 0, 0, 0)  # executed zero-padded, it would move to 0
        out["upload_after"] = ask(0xF5, 4)  # still at S: 4 bytes of it
        out["get_daq_list_mode_locked"] = ask(0xDF, 0, 0, 0)
        out["get_daq_event_info_locked"] = ask(0xD7, 0, 0, 0)
        seed = ask(0xF8, 0, 4)  # DAQ's seed, then a wrong key
        out["seed"] = seed
        out["wrong_key"] = ask(0xF7, 6, 1, 2, 3, 4, 5, 6)
        t_bad = time.monotonic()
        ask(0xFF, 0x00)
        for k in range(2000):  # 2000 periods of the plant, each as soon as it is answered
            lockstep_sample(k)
        out["samples_took_s"] = time.monotonic() - t_bad
        out["seed_after_samples"] = ask(0xF8, 0, 4)
        time.sleep(max(0.0, t_bad + 4.2 - time.monotonic()))  # --xcp-lockout-ms 4000
        out["seed_after_time"] = ask(0xF8, 0, 4)
    elif mode == "daq":
        from host_sim.xcp import a2l, key
        s_addr = a2l.objects(sys.argv[2])["S"].address
        seed = ask(0xF8, 0, 4)
        k = key.key_for(bytes.fromhex(open("s.hex").read().strip()), bytes(seed[2:8]), 4)
        out["unlock"] = ask(0xF7, 6, *k)
        ask(0xD6)  # FREE_DAQ
        ask(0xD5, 0, 2, 0)  # ALLOC_DAQ: 2 lists
        ask(0xD4, 0, 0, 0, 1)  # ALLOC_ODT: list 0, 1 ODT
        ask(0xD4, 0, 1, 0, 1)  # list 1, 1 ODT
        ask(0xD3, 0, 0, 0, 0, 2)  # ALLOC_ODT_ENTRY: list 0, ODT 0, 2 entries
        ask(0xD3, 0, 1, 0, 0, 2)
        # list 0: the timestamp first, then the entries: 4 bytes leave no room for it
        out["mode_ts"] = ask(0xE0, 0x10, 0, 0, 0, 0, 1, 0)
        ask(0xE2, 0, 0, 0, 0, 0)
        out["write_4_after_ts"] = ask(0xE1, 0xFF, 4, 0, *s_addr.to_bytes(4, "little"))
        out["write_3_after_ts"] = ask(0xE1, 0xFF, 3, 0, *s_addr.to_bytes(4, "little"))
        # list 1: 7 bytes of entries first, then the timestamp: refused the other way round
        ask(0xE2, 0, 1, 0, 0, 0)
        out["write_4"] = ask(0xE1, 0xFF, 4, 0, *s_addr.to_bytes(4, "little"))
        out["write_3"] = ask(0xE1, 0xFF, 3, 0, *s_addr.to_bytes(4, "little"))
        out["mode_ts_after"] = ask(0xE0, 0x10, 1, 0, 0, 0, 1, 0)
    elif mode == "limits":
        import struct
        from host_sim.bus.protocol import decode_actuator
        from host_sim.xcp import a2l, key
        objs = a2l.objects(sys.argv[2])
        seed = ask(0xF8, 0, 1)
        k = key.key_for(bytes.fromhex(open("s.hex").read().strip()), bytes(seed[2:8]), 1)
        out["unlock"] = ask(0xF7, 6, *k)
        for n in range(5):  # far from the reference: a large command
            u_before = lockstep_sample(n, [0.3, 0.0])
        out["u_before"] = u_before
        # no more samples: the firmware holds the command, lockstep time-out by time-out;
        # meanwhile, in one calibration between two ticks (100 ms apart), the slew limit
        # down to 100/s (0.1 a period) and the range narrowed to [-1e-5, 1e-5]
        for name, v in (("slew_per_s", 100.0), ("u_min", -1e-5), ("u_max", 1e-5)):
            out[name] = ask(0xF6, 0, 0, 0, *objs[name].address.to_bytes(4, "little"))
            out[name] = ask(0xF0, 4, *struct.pack("<f", v))
        m = bus.recv(timeout=2.0)
        while m is None or m.arbitration_id != 0x180:
            m = bus.recv(timeout=2.0)
        a = decode_actuator(m)
        out["u_after"], out["status_after"] = a.u, a.status
        m = bus.recv(timeout=2.0)
        while m is None or m.arbitration_id != 0x180:
            m = bus.recv(timeout=2.0)
        a = decode_actuator(m)
        out["u_next"], out["status_next"] = a.u, a.status
    elif mode == "seed":
        for k in range(5):
            lockstep_sample(k)
        out["seed"] = ask(0xF8, 0, 1)
    elif mode == "realtime":
        # right after each FW_SYNC (0x080), GET_STATUS: how far into the period is the answer?
        waits = []
        for _ in range(20):
            m = bus.recv(timeout=2.0)
            while m is None or m.arbitration_id != 0x080:
                m = bus.recv(timeout=2.0)
            t0 = time.monotonic()
            bus.send(can.Message(arbitration_id=CMD, data=bytes([0xFD]), is_extended_id=False))
            m = bus.recv(timeout=2.0)
            while m is not None and m.arbitration_id != RES:
                m = bus.recv(timeout=2.0)
            waits.append(None if m is None else time.monotonic() - t0)
        out["answer_after_s"] = waits
    ask(0xFE)
    print(json.dumps(out))
''')

SCRIPT = textwrap.dedent("""
    set -u
    {hub} >/dev/null & hub=$!
    sleep 0.2
    export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
    for run in {runs}; do
      {fw} -c vcan0 --params {params} {mode_args} --no-rt --quiet --xcp-secret-file {secret} \\
          --xcp-lockout-ms 4000 --lockstep-timeout-ms 100 --duration 30 2>>{tmp}/fw.err & fw=$!
      sleep 0.3
      (cd {tmp} && {py} {tmp}/client.py {client_mode} {fw})
      kill -INT $fw; wait $fw
    done
    kill $hub; wait $hub 2>/dev/null
""")


def _run(tmp_path, client_mode: str, mode_args: str, runs: int = 1) -> list[dict]:
    secret = tmp_path / "s.hex"
    secret.write_text("00112233445566778899aabbccddeeff\n")
    (tmp_path / "client.py").write_text(CLIENT)
    sh = SCRIPT.format(hub=HUB, shim=SHIM, fw=FW, params=PARAMS, secret=secret, tmp=tmp_path,
                       py=sys.executable, mode_args=mode_args, client_mode=client_mode,
                       runs=" ".join(str(i) for i in range(runs)))
    r = subprocess.run(["unshare", "-n", "sh", "-c", sh], cwd=REPO, capture_output=True,
                       text=True, timeout=240)
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    assert len(lines) == runs, r.stdout + r.stderr + (tmp_path / "fw.err").read_text()
    return [json.loads(ln) for ln in lines]


@needs_shim
def test_short_unknown_and_lockout_over_the_bus(tmp_path) -> None:
    [d] = _run(tmp_path, "defects", "--lockstep")
    assert d["set_mta"][0] == 0xFF
    assert d["short_set_mta"][:2] == [0xFE, 0x21]  # ERR_CMD_SYNTAX
    assert d["upload_after"][0] == 0xFF and len(d["upload_after"]) == 5  # the MTA stayed at S
    assert d["get_daq_list_mode_locked"][:2] == [0xFE, 0x20]  # ERR_CMD_UNKNOWN, not LOCKED
    assert d["get_daq_event_info_locked"][:2] == [0xFE, 0x20]
    assert d["seed"][:2] == [0xFF, 6]
    assert d["wrong_key"][:2] == [0xFE, 0x25]
    # 2000 periods (the old lock-out was 1000) in less than the 4 s did not end it ...
    assert d["samples_took_s"] < 4.0, d
    assert d["seed_after_samples"][:2] == [0xFE, 0x24]
    assert d["seed_after_time"][:2] == [0xFF, 6]  # ... 4 s of the clock did


@needs_shim
def test_a_timestamp_and_a_full_odt_are_refused_in_either_order(tmp_path) -> None:
    [d] = _run(tmp_path, "daq", "--lockstep")
    assert d["unlock"][0] == 0xFF
    assert d["mode_ts"][0] == 0xFF
    assert d["write_4_after_ts"][:2] == [0xFE, 0x2A]  # ERR_DAQ_CONFIG: 1 + 4 + 4 > 8
    assert d["write_3_after_ts"][0] == 0xFF  # the 3 bytes the timestamp leaves
    assert d["write_4"][0] == 0xFF and d["write_3"][0] == 0xFF  # 7 bytes, no timestamp
    assert d["mode_ts_after"][:2] == [0xFE, 0x2A]  # and now no room for one


@needs_shim
def test_a_range_narrowed_over_xcp_holds_from_the_next_period(tmp_path) -> None:
    """The command held between samples (lockstep time-outs) meets a range narrowed by one
    calibration at the very next tick: a move of about 10 where the slew allows 0.1 is a
    jump, flagged with the magnitude limit; the tick after keeps to the range, unflagged."""
    [d] = _run(tmp_path, "limits", "--lockstep")
    assert d["unlock"][0] == 0xFF and d["slew_per_s"][0] == 0xFF, d
    assert d["u_min"][0] == 0xFF and d["u_max"][0] == 0xFF, d
    assert abs(d["u_before"]) > 0.1, d  # a large command before
    assert abs(d["u_after"]) <= 1e-5 and d["status_after"] & 0x41 == 0x41, d  # MAG + JUMP
    assert abs(d["u_next"]) <= 1e-5 and not d["status_next"] & 0x40, d  # the jump: once


@needs_shim
def test_seeds_differ_between_two_starts_with_the_same_samples(tmp_path) -> None:
    a, b = _run(tmp_path, "seed", "--lockstep", runs=2)
    assert a["seed"][:2] == [0xFF, 6] and b["seed"][:2] == [0xFF, 6]
    assert a["seed"][2:8] != b["seed"][2:8]


@needs_shim
def test_in_real_time_an_answer_leaves_before_the_next_tick(tmp_path) -> None:
    [d] = _run(tmp_path, "realtime", "--rate 10")
    waits = d["answer_after_s"]
    # asked right after a tick of a 100 ms period: answered within its first half, not by the
    # next tick (the Linux firmware waited for it before: a round trip of about a period)
    assert None not in waits and max(waits) < 0.05, waits


def test_the_ping_percentiles_are_nearest_rank() -> None:
    from host_sim.xcp.latency import RoundTrips
    r = RoundTrips([float(i) for i in range(1, 101)], 0)  # 1..100 us
    assert r.percentile(0.5) == 50.0 and r.percentile(0.99) == 99.0  # not the maximum
    assert r.percentile(1.0) == 100.0 and r.percentile(0.0) == 1.0
    assert RoundTrips([], 3).percentile(0.5) != RoundTrips([], 3).percentile(0.5)  # NaN
