"""The DBC as the CAN ecosystem reads it: value tables, units, cycle times, comments that say
what the firmware does, and the directions of a recorded log."""
from __future__ import annotations

import can
import pytest

from host_sim.bus import protocol
from host_sim.bus.logs import mark_direction


def test_value_tables_give_names() -> None:
    db = protocol.database()
    health = db.get_message_by_name("FW_TLM_HEALTH")
    data = health.encode({"FaultState": 2, "Restarts": 0, "UnknownId": 0, "ErrorFrames": 0,
                          "TxDropped": 0})
    assert health.decode(data)["FaultState"] == "stale"
    theta = db.get_message_by_name("FW_TLM_THETA")
    data = theta.encode({"Net": 1, "Index": 0, "Reserved": 0, "Value": 1.0})
    assert theta.decode(data)["Net"] == "theta_g"


@pytest.mark.parametrize("message,signal,unit", [
    ("FW_ACTUATOR", "U", "N"), ("FW_TLM_METRIC", "S", "m/s"), ("FW_TLM_METRIC", "SDelta", "m/s"),
    ("FW_TLM_CONTROL", "Uc", "N"), ("FW_TLM_CONTROL", "Usw", "N"), ("PLANT_X1", "X1", "m"),
    ("FW_SYNC", "TimeUs", "us"), ("PLANT_TIME", "TimeUs", "us")])
def test_physical_signals_have_units(message: str, signal: str, unit: str) -> None:
    sig = protocol.database().get_message_by_name(message).get_signal_by_name(signal)
    assert sig.unit == unit


def test_cycle_times_and_the_stale_comment() -> None:
    db = protocol.database()
    for m in db.messages:
        assert m.cycle_time in (1, 10), m.name   # per period, or per telemetry group
    assert db.get_message_by_name("FW_TLM_HEALTH").cycle_time == 10
    comment = db.get_message_by_name("FW_TLM_HEALTH").get_signal_by_name("FaultState").comment
    assert "u_safe" in comment and "command 0" not in comment


def test_directions_are_the_plants_view() -> None:
    plant = mark_direction(can.Message(arbitration_id=0x100, data=bytes(8)))
    firmware = mark_direction(can.Message(arbitration_id=0x180, data=bytes(8)))
    sync = mark_direction(can.Message(arbitration_id=0x080, data=bytes(8)))
    unknown = mark_direction(can.Message(arbitration_id=0x7FF, data=bytes(8)))
    assert (plant.is_rx, firmware.is_rx, sync.is_rx, unknown.is_rx) == (False, True, True, True)


def test_telemetry_groups_are_placed_by_their_time_frame() -> None:
    """FW_TLM_TIME ends each group: its TimeUs (unwrapped across 2^32) gives every frame of
    the group its time on the firmware's clock; a group cut short gets none."""
    from types import SimpleNamespace

    from host_sim.bus import fastcodec
    from host_sim.bus.node import PlantNode
    lay = fastcodec.layouts()
    metric, tlm_time = lay["FW_TLM_METRIC"], lay["FW_TLM_TIME"]
    raw = []
    for i, us in enumerate([2**32 - 5000, 2**32 - 1000, 3000]):  # wraps between 2 and 3
        raw.append((float(i), metric.frame_id, metric.encode({"S": 0.5, "SDelta": 0.0})))
        raw.append((float(i), tlm_time.frame_id, tlm_time.encode({"Counter": i, "TimeUs": us})))
    raw.append((9.0, metric.frame_id, metric.encode({"S": 1.0, "SDelta": 0.0})))
    obj = SimpleNamespace(telemetry=[])
    PlantNode.decode_telemetry(obj, raw, t0_us=2**32 - 5000)  # type: ignore[arg-type]
    fw_t = [t["fw_t"] for t in obj.telemetry]
    assert fw_t[:6] == pytest.approx([0.0, 0.0, 0.004, 0.004, 0.008, 0.008])
    assert fw_t[6] != fw_t[6]  # NaN: its group never ended


def test_cantools_monitor_shows_names_and_units(monkeypatch) -> None:
    """cantools monitor, as shipped, on the DBC as it is (strict loading): every frame of
    the protocol decodes, with units, one-bit flags by name and value tables as words."""
    import argparse
    import curses

    import can
    from cantools.subparsers import monitor

    for fn in ("use_default_colors", "curs_set", "init_pair"):
        monkeypatch.setattr(curses, fn, lambda *a: None)

    class Screen:  # what Monitor asks of a curses window
        def getmaxyx(self):
            return (50, 160)

        def keypad(self, *_a):
            pass

        def nodelay(self, *_a):
            pass

    ap = argparse.ArgumentParser()
    monitor.add_subparser(ap.add_subparsers())
    args = ap.parse_args(["monitor", "-i", "virtual", "-c", "rbfctl_test", str(protocol.DBC)])
    mon = monitor.Monitor(Screen(), args)
    try:
        frames = protocol.sample_frames(5, 1000, [0.1, -0.2], protocol.FLAG_LOCKSTEP)
        frames.append(protocol.encode("FW_ACTUATOR", Counter=3, U=1.5, Echo=5,
                                    **protocol.status_signals(0x28)))  # safe + stale
        frames.append(protocol.encode("FW_TLM_HEALTH", Counter=1, FaultState=2))
        for f in frames:
            f.timestamp = 1.0
            assert mon.try_update_message(f) == monitor.MessageFormattingResult.Ok
        text = "\n".join(line for lines in mon._formatted_messages.values() for line in lines)
    finally:
        mon._notifier.stop()
        mon._notifier.bus.shutdown()
    assert "U: 1.5 N" in text
    assert "Stale: 1" in text and "Safe: 1" in text and "Switching: 0" in text
    assert "Lockstep: 1" in text and "Restart: 0" in text
    assert "FaultState: stale" in text
    assert "X1: 0.1" in text and "m" in text
    assert not mon._messages_with_error
    assert isinstance(frames[0], can.Message)
