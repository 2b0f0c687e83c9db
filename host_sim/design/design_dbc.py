"""A DBC for one design: firmware/comm/rbfctl.dbc with the plant's own names and units.

The frames, their ids and every signal's bits, scale and offset stay exactly as the
firmware packs them (the firmware is unchanged); what changes is what a bus tool shows: the
units of X1..Xn (the plant file's states), of U, Uc and Usw (its input), of S and SDelta
(the unit of x_n, as S = (d/dt + lambda)^(n-1) e), U's range the actuator's [u_min, u_max],
and each signal's comment names the plant's quantity. Units travel in PARAMS.json's
meta.units (signal_units), which the design writes.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import cantools

from host_sim.support.atomic import write_text_atomic
from host_sim.support.paths import DBC


def signal_units(states: list[tuple[str, str]], u_name: str, u_unit: str) -> dict[str, Any]:
    """PARAMS.json's meta.units: the states' and the input's names and units, and S's."""
    return {"states": [{"name": n, "unit": u} for n, u in states],
            "input": {"name": u_name, "unit": u_unit},
            "S": states[-1][1]}


def design_dbc(units: dict[str, Any], u_range: tuple[float, float], plant: str) -> str:
    """The DBC text for a design whose meta.units is units."""
    db = cantools.database.load_file(str(DBC))
    assert isinstance(db, cantools.database.can.Database)
    states = units["states"]
    for i, st in enumerate(states):
        sig = db.get_message_by_name(f"PLANT_X{i + 1}").get_signal_by_name(f"X{i + 1}")
        sig.unit = st["unit"]
        sig.comment = f"{plant}: x{i + 1}, {st['name']} ({st['unit'] or 'no unit'})"
    for i in range(len(states), 4):
        sig = db.get_message_by_name(f"PLANT_X{i + 1}").get_signal_by_name(f"X{i + 1}")
        sig.unit = ""
        sig.comment = f"{plant}: not used (order {len(states)})"
    inp = units["input"]
    for frame, name, what in (("FW_ACTUATOR", "U", "the command"),
                              ("FW_TLM_CONTROL", "Uc", "the adaptive term u_c (18)"),
                              ("FW_TLM_CONTROL", "Usw", "the switching term u_sw (19)")):
        sig = db.get_message_by_name(frame).get_signal_by_name(name)
        sig.unit = inp["unit"]
        sig.comment = f"{plant}: {what}, {inp['name']} ({inp['unit'] or 'no unit'})"
    u = db.get_message_by_name("FW_ACTUATOR").get_signal_by_name("U")
    u.minimum, u.maximum = float(u_range[0]), float(u_range[1])
    for name in ("S", "SDelta"):
        db.get_message_by_name("FW_TLM_METRIC").get_signal_by_name(name).unit = units["S"]
    return db.as_dbc_string()


def write_design_dbc(params: dict[str, Any], path: Path) -> Path:
    """Write the design's DBC (params: its PARAMS.json, with meta.units)."""
    from host_sim.sil.params import actuator_range
    write_text_atomic(path, design_dbc(params["meta"]["units"], actuator_range(params),
                                       str(params["meta"]["plant"])))
    return path
