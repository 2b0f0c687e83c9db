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
