"""HIL over SocketCAN, end to end: the firmware process against the plant or raw frames."""
from __future__ import annotations

import math
import os
import struct
import subprocess
import sys
import time

import can
import numpy as np
import pytest

from conftest import CHANNEL, REPO
from host_sim.bus import hil, protocol
from host_sim.bus.channel import open_bus
from host_sim.bus.hil_result import summary
from host_sim.sil import params as params_mod
from host_sim.sil.native import SilController
from host_sim.sil.runner import run_case


@pytest.mark.parametrize("mode", ["paper", "discrete"])
def test_lockstep_reproduces_sil_exactly(short_pulse_scenario, tmp_path, mode) -> None:
    """Same x and u, bit for bit, as the in-process run, in both switching modes; the
    switching term was exercised."""
    sc = short_pulse_scenario
    case = sc.case("pulse_fixed_sw")
    p = sc.params()
    p["switching_mode"] = mode
    r = hil.run_hil(sc, case, CHANNEL, "lockstep", tmp_path, params=p)
    s = run_case(sc, case, SilController, params=p)
    assert len(r.t) == len(s.t) == 800
    assert np.array_equal(r.x, s.x)
    assert np.array_equal(r.u, s.col("u"))
    fw = r.firmware
    assert fw["controlled"] == 800 and fw["switching_steps"] > 0
    assert fw["bad_crc"] == fw["bad_counter"] == fw["bad_value"] == fw["incomplete"] == 0
    assert any(t["name"] == "FW_TLM_METRIC" for t in r.telemetry)
    # each group is placed by its FW_TLM_TIME on the controller's clock: a group every 10
    # ticks (divider 10). A lockstep time-out tick (the emulator stalled) is a tick without
    # a sample, so groups are at most 10 samples apart, on whole periods, never backwards;
    # groups of the time-out ticks before the first sample carry the controller's clock, 0
    times = np.array([t["fw_t"] for t in r.telemetry if t["name"] == "FW_TLM_TIME"])
    t = times[times > 0]
    assert t.size >= 70 and 0 < t[0] <= 0.01 and t[-1] <= 0.8 + 1e-9
    steps = np.diff(t)
    assert np.all(steps >= 0) and np.all(steps <= 0.01 + 1e-9)
    assert np.allclose(t * 1000, np.round(t * 1000), atol=1e-6)
    assert np.all(times[: times.size - t.size] == 0)
    assert [p[-4:] for p in r.bus_logs] == [".log", ".asc", ".blf", ".mf4"]
    for path in r.bus_logs:  # the bus was recorded, plant frames Tx and firmware frames Rx
        msgs = list(can.LogReader(path))
        assert {0x100, 0x180} <= {m.arbitration_id for m in msgs}
        assert {m.is_rx for m in msgs if m.arbitration_id == 0x100} == {False}
        assert {m.is_rx for m in msgs if m.arbitration_id == 0x180} == {True}


@pytest.mark.parametrize("name", ["cruise", "dcmotor3", "twomass"])
def test_lockstep_is_sil_for_orders_1_3_and_4(tmp_path, name: str) -> None:
    """The protocol carries 1 to 4 states: library plants of orders 1, 3 and 4, designed by
    host_sim design, run over the bus bit for bit as in SIL."""
    from host_sim.design.designer import scenario_text, train
    from host_sim.plant import plantfile
    from host_sim.sil import scenario as scenario_mod
    model = plantfile.find(name)
    tr = train(model)
    p_path = tmp_path / "p.json"
    params_mod.save(tr.params, p_path)
    sc_path = tmp_path / "s.toml"
    sc_path.write_text(scenario_text(model, p_path.name))
    sc = scenario_mod.load(sc_path)
    sc.duration_s = 0.5
    case = sc.case("design")
    r = hil.run_hil(sc, case, CHANNEL, "lockstep", tmp_path / "out", params=tr.params)
    s = run_case(sc, case, SilController, params=tr.params)
    assert r.x.shape == s.x.shape == (500, model.order)
    assert np.array_equal(r.x, s.x)
    assert np.array_equal(r.u, s.col("u"))
    assert r.firmware["controlled"] == 500


def test_a_campaign_run_replays_over_the_bus(tmp_path) -> None:
    """A campaign draw saved as its worst-run scenario (sampled plant, initial state,
    disturbance scale, noise seed, reference scale, sensor noise) runs over the bus with the
    command line `make hil SCENARIO= CASE=` uses, identical to SIL (else exit 4)."""
    from host_sim.campaign import draws
    from host_sim.campaign import report as campaign_report
    c = draws.load(REPO / "host_sim" / "campaigns" / "paper.toml")
    sc, _, model, _ = draws.setup(c)
    d = draws.sample(c, model, [float(v) for v in sc.plant["x0"]], 17)
    row = {**{f"p_{k}": v for k, v in d["values"].items()},
           **{f"x0_{j + 1}": v for j, v in enumerate(d["x0"])}, "dist_scale": d["scale"],
           "noise_seed": d["noise_seed"], "reference_scale": d["reference_scale"]}
    path = tmp_path / "run-000017.toml"
    campaign_report.replay_scenario(c, row, path)
    proc = subprocess.run([sys.executable, "-m", "host_sim", "hil", str(path), "--case",
                           "adapt_sw", "-c", CHANNEL, "--mode", "lockstep", "--steps", "300",
                           "--compare-sil",
                           "--no-bus-log", "-q", "--out", str(tmp_path / "out")],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "identical" in proc.stdout + proc.stderr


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
    frames = protocol.sample_frames(c, rig.t_us, [0.0, 0.0], protocol.FLAG_LOCKSTEP)
    bad = bytearray(frames[1].data)
    bad[1] ^= 0xFF
    rig.bus.send(frames[0])
    rig.send_raw(frames[1].arbitration_id, bytes(bad))
    rig.bus.send(frames[2])
    assert rig.answer(c, timeout=0.5, scaled=False) is None
    # wrong length (7 bytes) and an unknown id in the plant's block
    rig.send_raw(0x101, bytes(7))
    rig.send_raw(0x105, bytes(8))
    # NaN, +Inf, -Inf (the DBC's range is the float's: any finite value is one)
    for bad_x in (math.nan, math.inf, -math.inf):
        c = rig.sample((bad_x, 0.0))
        assert rig.answer(c, timeout=0.5, scaled=False) is None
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
    c = rig.sample((0.2, 0.0), flags=protocol.FLAG_RESTART)
    assert rig.answer(c) is not None
    for _ in range(5):
        assert rig.answer(rig.sample((0.2, 0.0))) is not None
    # time going backwards without the flag is a restart too
    rig.t_us = 0
    assert rig.answer(rig.sample((0.2, 0.0))) is not None
    res = rig.stop()
    assert res["restarts"] == 2
    assert res["controlled"] == 17 and res["rejected_inputs"] == 0


def test_a_frame_flood_does_not_starve_the_firmware(rig) -> None:
    """An endless stream of frames used to keep app_bridge_drain() reading forever: no
    FW_ACTUATOR, no stale fault, SIGTERM ignored. Now each tick reads a bounded portion."""
    import threading
    assert rig.answer(rig.sample((0.1, 0.0))) is not None
    stop = threading.Event()
    flood_bus = open_bus(CHANNEL)

    def flood() -> None:
        import can
        msg = can.Message(arbitration_id=0x150, data=bytes(8), is_extended_id=False)
        while not stop.is_set():
            try:
                flood_bus.send(msg, timeout=0.01)
            except can.CanError:
                pass  # the queue is full: the point of the exercise

    t = threading.Thread(target=flood, daemon=True)
    t.start()
    try:
        beats = rig.drain(1.5)
    finally:
        stop.set()
        t.join(timeout=10)
        flood_bus.shutdown()
    assert any(a.has("stale") for a in beats), "no stale heartbeat under the flood"
    start = time.monotonic()
    res = rig.stop()
    assert time.monotonic() - start < 10.0
    assert res["exit"] == 0 and res["stale_faults"] >= 1 and res["unknown_id"] > 100


def test_frames_lost_in_the_receive_queue_are_counted(make_rig) -> None:
    """A burst faster than a slow loop reads: what the kernel drops from the socket's queue
    (SO_MEMINFO) is counted, so received + lost accounts for every frame sent. It used to be
    lost silently (1.4% of a 60,000-frame flood)."""
    # 64 frames per 10 ms tick; without XCP, whose commands the loop would otherwise read
    # between ticks as they come, so the burst piles up in the queue for the tick
    rig = make_rig(lockstep=False, extra=["--rate", "100", "--no-xcp"])
    sent = 20000
    subprocess.run(["cangen", CHANNEL, "-g", "0", "-I", "150", "-L", "8", "-D", "i",
                    "-n", str(sent)], check=True, timeout=300)
    time.sleep(sent / 6400 + 2.0)  # let the loop read what is still queued
    res = rig.stop()
    assert res["rx_queue_lost"] > 0, res
    assert res["rx_frames"] + res["rx_queue_lost"] == sent, res
    assert f"lost in the receive queue {res['rx_queue_lost']}" in res["stderr"]
    assert "ticks on time" in res["stderr"] and "periods skipped" in res["stderr"]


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
    """At 1 kHz: the plant answers every FW_SYNC, actuator frames arrive, latency, the
    firmware's lateness, the plant's answer time and CPU share are reported."""
    sc = short_pulse_scenario
    r = hil.run_hil(sc, sc.case("adapt"), CHANNEL, "realtime", tmp_path, steps=300)
    s = summary(r)
    assert s["steps"] == 300
    assert r.firmware["controlled"] > 0
    assert r.firmware["periods"] > 0
    assert s["latency_ms"] is not None and s["latency_ms"]["p50"] > 0
    assert np.all(np.isfinite(r.x))
    assert r.fw_t is not None and np.all(np.diff(r.fw_t) > 0)  # the firmware's clock
    assert 0 < s["plant_cpu_percent"] <= 100.0 * os.cpu_count()
    assert set(s["plant_rt_settings"]) == {"SCHED_FIFO", "mlockall", "timer slack",
                                           "garbage collector", "CPU", "firmware spin"}
    assert s["plant_rt_settings"]["CPU"] == "any (not pinned)"
    assert s["plant_rt_settings"]["firmware spin"] == "off (sleeps to each tick)"
    assert r.firmware["spun"] == 0 and r.firmware["cpu"] == -1
    assert r.firmware["late_samples_waited"] >= 0  # the firmware's window for late samples
    assert "late samples waited for and controlled" in r.firmware["stderr"]


def test_realtime_on_the_firmwares_clock_is_the_sil_run(short_pulse_scenario, tmp_path) -> None:
    """The firmware is the time master (FW_SYNC): at a rate the plant keeps up with (25 Hz
    under software emulation), every period after the first is controlled, on the
    firmware's clock, and the trajectory is the SIL run's, number for number. The plant asks
    for no SCHED_FIFO here: in the emulated kernel a FIFO plant delays the kernel's deferred
    delivery of vcan frames, which then reach the firmware in bursts (5 of 40 controlled)."""
    sc = short_pulse_scenario
    case = sc.case("pulse_fixed_sw")
    r = hil.run_hil(sc, case, CHANNEL, "realtime", tmp_path, steps=200, rate_hz=25.0,
                    plant_rt=False)
    assert {k: v for k, v in r.rt_settings.items() if k not in ("CPU", "firmware spin")} \
        == dict.fromkeys(("SCHED_FIFO", "mlockall", "timer slack", "garbage collector"),
                         "off (not asked for)")
    assert r.controlled is not None and bool(np.all(r.controlled[1:])), \
        int(np.sum(~r.controlled[1:]))
    assert r.firmware["stale_faults"] == 0
    assert r.fw_t is not None and np.all(np.diff(r.fw_t) > 0)  # the firmware's clock (its
    # spacing is the emulator's timing, which tests do not assert)
    ref = run_case(sc, case, SilController)
    assert np.array_equal(r.x, ref.x[:200])
    assert np.array_equal(r.u, ref.col("u")[:200])


def test_crc_matches_the_reference_check_value() -> None:
    """CRC-8/SAE-J1850 check value, Python side (the C side is in tests/c/test_protocol.c)."""
    assert protocol.crc8(b"123456789") == 0x4B
    f = protocol.encode("FW_ACTUATOR", Counter=3, U=1.5, Echo=9, **protocol.status_signals(4))
    act = protocol.decode_actuator(f)
    assert act is not None and act.u == struct.unpack("<f", struct.pack("<f", 1.5))[0]
