"""The DBC a design writes: the plant's units and names on the firmware's frames, every frame
packed exactly as firmware/comm/rbfctl.dbc packs it."""
from __future__ import annotations

import json
import random

import cantools

from conftest import REPO
from host_sim.design.designer import design
from host_sim.plant import plantfile


def test_the_design_dbc_has_the_plants_units_and_the_firmwares_layout(tmp_path) -> None:
    s = design(plantfile.find("maglev"), tmp_path, progress=False)
    ours = cantools.database.load_file(s["dbc"])
    base = cantools.database.load_file(str(REPO / "firmware" / "comm" / "rbfctl.dbc"))
    x1 = ours.get_message_by_name("PLANT_X1").get_signal_by_name("X1")
    assert x1.unit == "m" and "gap" in x1.comment
    assert ours.get_message_by_name("PLANT_X2").get_signal_by_name("X2").unit == "m/s"
    u = ours.get_message_by_name("FW_ACTUATOR").get_signal_by_name("U")
    assert u.unit == "A^2" and (u.minimum, u.maximum) == (0.0, 9.0)
    assert ours.get_message_by_name("FW_TLM_METRIC").get_signal_by_name("S").unit == "m/s"
    params = json.loads((tmp_path / "maglev_params.json").read_text())
    assert params["meta"]["units"]["input"] == {"name": "coil current squared", "unit": "A^2"}
    # the same ids, lengths and bits: random values pack to the same bytes both ways
    rng = random.Random(3)
    assert [m.frame_id for m in ours.messages] == [m.frame_id for m in base.messages]
    for mb in base.messages:
        mo = ours.get_message_by_frame_id(mb.frame_id)
        assert mo.length == mb.length
        for _ in range(20):
            values = {}
            for sig in mb.signals:
                lo = sig.minimum if sig.minimum is not None else 0
                hi = sig.maximum if sig.maximum is not None else 1
                v = rng.uniform(lo, hi)
                values[sig.name] = v if sig.is_float else int(round(v))
            assert mo.encode(values, strict=False) == mb.encode(values, strict=False)


VESSEL = '''name = "vessel"
description = "a pressure vessel in Pa, filled by a pump, venting to the atmosphere"
source = "tests: a plant whose state is far beyond +-10,000"
order = 1
input = { name = "pump flow", unit = "Pa/s" }
states = [{ name = "pressure", unit = "Pa", region = [90000.0, 130000.0] }]

[dynamics]
f = "-(x1 - p_atm)/tau"
g = "k"

[parameters]
tau = { nominal = 5.0, range = [4.0, 6.0], unit = "s" }
p_atm = { nominal = 100000.0, range = [99000.0, 101000.0], unit = "Pa" }
k = { nominal = 1.0, range = [0.9, 1.1], unit = "1" }

[target]
text = "RMS pressure error <= 500 Pa after 2 s"
rms_e_max = 500.0

[design]
ts_s = 0.005
u_min = -20000.0
u_max = 20000.0
slew_per_s = 1000000.0
duration_s = 6.0
transient_s = 2.0
'''


def test_the_ranges_and_cycle_times_come_from_the_design(tmp_path) -> None:
    """A plant in Pa (its region [90,000, 130,000]): the DBC's pressure range covers the
    region (rbfctl.dbc's +-10,000 does not), every plant frame and the actuator frame have
    the design's Ts as their cycle time, the telemetry 10 Ts; and the firmware's own bus
    check takes such samples (rbfctl.dbc's range is the float's), so no warning."""
    plant = tmp_path / "vessel.toml"
    plant.write_text(VESSEL)
    s = design(plantfile.find(str(plant)), tmp_path / "out", progress=False)
    db = cantools.database.load_file(s["dbc"])
    x1 = db.get_message_by_name("PLANT_X1").get_signal_by_name("X1")
    assert x1.unit == "Pa"
    assert x1.minimum <= 90000.0 and x1.maximum >= 130000.0
    assert x1.maximum - x1.minimum <= 4 * 40000.0  # the region with a margin, not anything
    assert (x1.minimum, x1.maximum) != (-10000.0, 10000.0)
    for name in ("PLANT_TIME", "PLANT_X1", "FW_ACTUATOR", "FW_SYNC"):
        assert db.get_message_by_name(name).cycle_time == 5, name
    for name in ("FW_TLM_METRIC", "FW_TLM_TIME"):
        assert db.get_message_by_name(name).cycle_time == 50, name
    assert "Ts = 5 ms" in db.get_message_by_name("PLANT_X1").comment
    assert not any("rejects such samples" in w for w in s["warnings"])
    # a value in the region encodes and decodes within the DBC's range (strict cantools)
    msg = db.get_message_by_name("PLANT_X1")
    data = msg.encode({"Counter": 1, "Crc": 0, "Reserved": 0, "X1": 101325.0}, strict=True)
    assert abs(msg.decode(data)["X1"] - 101325.0) < 0.01


def test_a_region_inside_the_firmwares_range_gets_no_warning() -> None:
    from host_sim.design.design_dbc import bus_range_warnings, cycle_ms, state_range
    assert bus_range_warnings([(-0.75, 0.75), (-10.0, 10.0)], ["x", "v"]) == []
    lo, hi = state_range((-0.75, 0.75))
    assert lo <= -1.5 and hi >= 1.5 and hi < 1.6
    assert state_range((20.0, 100.0)) == (-20.0, 140.0)
    assert cycle_ms(0.001) == 1 and cycle_ms(0.01) == 10 and cycle_ms(0.0005) == 1
