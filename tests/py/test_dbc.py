"""The DBC as the CAN ecosystem reads it: value tables, units, cycle times, comments that say
what the firmware does, and the directions of a recorded log."""
from __future__ import annotations

import can
import pytest

from host_sim import canbus
from host_sim.hil import mark_direction


def test_value_tables_give_names() -> None:
    db = canbus.database()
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
    sig = canbus.database().get_message_by_name(message).get_signal_by_name(signal)
    assert sig.unit == unit


def test_cycle_times_and_the_stale_comment() -> None:
    db = canbus.database()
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
