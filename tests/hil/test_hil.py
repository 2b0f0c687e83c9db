"""HIL over SocketCAN, end to end: the firmware process against the plant or raw frames."""
from __future__ import annotations

import math
import struct
import subprocess
import time

import numpy as np

from host_sim import canbus, hil
from host_sim.runner import run_case
from host_sim.sil import SilController

from conftest import CHANNEL, REPO


def test_lockstep_reproduces_sil_exactly(short_pulse_scenario, tmp_path) -> None:
    """Same x and u, bit for bit, as the in-process run; the switching term was exercised."""
    sc = short_pulse_scenario
    case = sc.case("pulse_fixed_sw")
    r = hil.run_hil(sc, case, CHANNEL, "lockstep", tmp_path)
    s = run_case(sc, case, SilController)
    assert len(r.t) == len(s.t) == 800
    assert np.array_equal(r.x, s.x)
    assert np.array_equal(r.u, s.col("u"))
    fw = r.firmware
    assert fw["controlled"] == 800 and fw["switching_steps"] > 0
    assert fw["bad_crc"] == fw["bad_counter"] == fw["bad_value"] == fw["incomplete"] == 0
    assert any(t["name"] == "FW_TLM_METRIC" for t in r.telemetry)
    for path in r.bus_logs:  # the bus was recorded
        text = open(path).read()
        assert "100" in text and "180" in text


def test_stale_state_commands_safe_output_and_recovers(rig) -> None:
    """No fresh sample for stale_periods lockstep time-outs: u = 0 with the stale bit; a new
    sample clears it."""
    for _ in range(20):
        assert rig.answer(rig.sample((0.1, 0.0))) is not None
    beats = rig.drain(0.8)  # 5 periods x 50 ms time-out, with margin
    stale = [a for a in beats if a.has("stale")]
    assert stale, "no stale heartbeat"
    assert all(a.u == 0.0 and a.has("safe") for a in stale)
    act = rig.answer(rig.sample((0.1, 0.0)))
    assert act is not None and not act.has("stale")
    res = rig.stop()
    assert res["stale_faults"] == 1 and res["recoveries"] == 1 and res["state"] == 0


def test_bad_frames_are_rejected_and_counted(rig) -> None:
    """Bad CRC, repeated and stale counters, wrong length, unknown id, NaN/Inf and out-of-range
    values never reach the controller, and each is counted."""
    assert rig.answer(rig.sample((0.0, 0.0))) is not None
    good = 1
    # bad CRC on PLANT_X1 of an otherwise good sample
    c = rig.counter = (rig.counter + 1) & 0xFF
    rig.t_us += 1000
    frames = canbus.sample_frames(c, rig.t_us, [0.0, 0.0], canbus.FLAG_LOCKSTEP)
    bad = bytearray(frames[1].data)
    bad[1] ^= 0xFF
    rig.bus.send(frames[0])
    rig.send_raw(frames[1].arbitration_id, bytes(bad))
    rig.bus.send(frames[2])
    assert rig.answer(c, timeout=0.5) is None
    # wrong length (7 bytes) and an unknown id in the plant's block
    rig.send_raw(0x101, bytes(7))
    rig.send_raw(0x105, bytes(8))
    # NaN, Inf, out of range (DBC: |x| <= 10000)
    for bad_x in (math.nan, math.inf, 1e5):
        c = rig.sample((bad_x, 0.0))
        assert rig.answer(c, timeout=0.5) is None
    # a good sample, then the same counter again (repeated), then an older one (stale)
    c = rig.sample((0.0, 0.0))
    assert rig.answer(c) is not None
    good += 1
    rig.sample((0.0, 0.0), counter=c)
    rig.sample((0.0, 0.0), counter=(c - 5) & 0xFF)
    c = rig.sample((0.0, 0.0))
    assert rig.answer(c) is not None
    good += 1
    res = rig.stop()
    assert res["bad_crc"] == 1
    assert res["bad_length"] == 1
    assert res["unknown_id"] == 1
    assert res["bad_value"] == 3
    assert res["bad_counter"] == 6  # 3 frames of the repeated sample + 3 of the stale one
    assert res["incomplete"] == 1   # the sample that lost its PLANT_X1 to the CRC check
    assert res["controlled"] == good
    assert res["rejected_inputs"] == 0  # the controller never saw a bad value


def test_plant_restart_is_followed(rig) -> None:
    """A plant that restarts (counter and time from the start) is controlled again."""
    for _ in range(10):
        assert rig.answer(rig.sample((0.2, 0.0))) is not None
    rig.counter, rig.t_us = 0, 0
    c = rig.sample((0.2, 0.0), flags=canbus.FLAG_RESTART)
    assert rig.answer(c) is not None
    for _ in range(5):
        assert rig.answer(rig.sample((0.2, 0.0))) is not None
    # time going backwards without the flag is a restart too
    rig.t_us = 0
    assert rig.answer(rig.sample((0.2, 0.0))) is not None
    res = rig.stop()
    assert res["restarts"] == 2
    assert res["controlled"] == 17 and res["rejected_inputs"] == 0


def test_firmware_restart_is_reported_and_survived(short_pulse_scenario, tmp_path) -> None:
    """The firmware dies mid-run and a new one starts: the plant reports the outage and
    finishes the run."""
    sc = short_pulse_scenario
    case = sc.case("adapt")
    p = hil.case_params(sc, case)
    p_path = tmp_path / "p.json"
    hil.params_mod.save(p, p_path)
    fw = [hil.Firmware(p_path, CHANNEL, True, tmp_path / "fw0.json")]
    plant = hil.BusPlant(sc, case, p, CHANNEL)

    def on_step(pl, k):  # kill the firmware at step 100, start a new one
        if k == 100:
            fw[0].kill()
            fw.append(hil.Firmware(p_path, CHANNEL, True, tmp_path / "fw1.json"))
    try:
        plant.wait_for_firmware()
        r = plant.run_lockstep(steps=200, answer_timeout_s=0.5, on_step=on_step)
    finally:
        plant.close()
        summary = fw[-1].stop()
    assert len(r.t) == 200
    assert r.outages >= 1
    assert summary["controlled"] >= 99


def test_missing_interface_says_how_to_create_it(tmp_path) -> None:
    proc = subprocess.run([str(hil.FIRMWARE), "--can", "nosuch0", "--params",
                           str(REPO / "host_sim" / "scenarios" / "paper_params.json")],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 3
    assert "ip link add dev nosuch0 type vcan" in proc.stderr
    proc = subprocess.run([str(REPO / ".venv" / "bin" / "python"), "-m", "host_sim", "hil",
                           "--channel", "nosuch0", "--steps", "5", "--out", str(tmp_path)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2
    assert "ip link add dev nosuch0 type vcan" in proc.stderr


def test_candump_shows_traffic_and_cansend_injects(make_rig) -> None:
    """can-utils work against a running firmware: candump sees its frames, cansend reaches it."""
    rig = make_rig(lockstep=False)  # real time: it transmits every period
    dump = subprocess.run(["candump", "-n", "10", "-T", "5000", CHANNEL], capture_output=True,
                          text=True, timeout=30)
    assert " 180 " in dump.stdout or "180  [8]" in dump.stdout, dump.stdout
    subprocess.run(["cansend", CHANNEL, "101#0011"], check=True, timeout=10)  # 2 bytes
    time.sleep(0.3)
    res = rig.stop()
    assert res["bad_length"] == 1


def test_realtime_run_answers_and_reports_timing(short_pulse_scenario, tmp_path) -> None:
    """Both clocks free-running: actuator frames arrive, latency and jitter are reported."""
    sc = short_pulse_scenario
    r = hil.run_hil(sc, sc.case("adapt"), CHANNEL, "realtime", tmp_path, steps=300)
    s = hil.summary(r)
    assert s["steps"] == 300
    assert r.firmware["controlled"] > 0
    assert r.firmware["periods"] > 0
    assert s["latency_ms"] is not None and s["latency_ms"]["p50"] > 0
    assert np.all(np.isfinite(r.x))


def test_crc_matches_the_reference_check_value() -> None:
    """CRC-8/SAE-J1850 check value, Python side (the C side is in tests/c/test_protocol.c)."""
    assert canbus.crc8(b"123456789") == 0x4B
    f = canbus.encode("FW_ACTUATOR", Counter=3, U=1.5, Status=4, Echo=9)
    act = canbus.decode_actuator(f)
    assert act is not None and act.u == struct.unpack("<f", struct.pack("<f", 1.5))[0]
