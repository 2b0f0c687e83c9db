"""A DBC for one design: firmware/comm/rbfctl.dbc with the plant's own names and units.

The frames, their ids and every signal's bits, scale and offset stay exactly as the
firmware packs them (the firmware is unchanged); what changes is what a bus tool shows: the
units of X1..Xn (the plant file's states), of U, Uc and Usw (its input), of S and SDelta
(the unit of x_n, as S = (d/dt + lambda)^(n-1) e), U's range the actuator's [u_min, u_max],
and each signal's comment names the plant's quantity. Units travel in PARAMS.json's
meta.units (signal_units), which the design writes.

Two more things come from the design, not from rbfctl.dbc's defaults: each state's range is
the plant's region widened to twice its span about its centre (state_range), not
+-10,000, and each message's GenMsgCycleTime is the design's Ts (the plant frames and the
actuator frame every period, the telemetry every telemetry_divider periods), not 1 ms and
10 ms. The firmware's own range check of a sample is rbfctl.dbc's and is not changed by
this file: bus_range_warnings says when a region goes beyond it.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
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


PLANT_FRAMES = ("PLANT_TIME", "PLANT_X1", "PLANT_X2", "PLANT_X3", "PLANT_X4", "FW_SYNC",
                "FW_ACTUATOR")  # one of each per control period
Region = Sequence[float]


def _outward(v: float, up: bool) -> float:
    """v rounded away from the region to 4 significant digits (a range a reader can read)."""
    if v == 0.0 or not math.isfinite(v):
        return v
    q = 10.0 ** (math.floor(math.log10(abs(v))) - 3)
    return (math.ceil(v / q) if up else math.floor(v / q)) * q


def state_range(region: Region) -> tuple[float, float]:
    """A state's DBC range: its region widened to twice its span about the centre (what a
    running plant may reach past the region the design covers), rounded outward."""
    lo, hi = float(region[0]), float(region[1])
    half = hi - lo if hi > lo else max(abs(lo), 1.0)
    centre = 0.5 * (lo + hi)
    return _outward(centre - half, False), _outward(centre + half, True)


def firmware_state_range() -> tuple[float, float]:
    """The range the firmware's bus check accepts for a state (rbfctl.dbc's X1, from which
    the firmware's C is generated)."""
    db = cantools.database.load_file(str(DBC))
    assert isinstance(db, cantools.database.can.Database)
    x1 = db.get_message_by_name("PLANT_X1").get_signal_by_name("X1")
    assert x1.minimum is not None and x1.maximum is not None
    return float(x1.minimum), float(x1.maximum)


def bus_range_warnings(regions: Sequence[Region], names: Sequence[str]) -> list[str]:
    """A warning for each state whose region reaches past what the firmware accepts on the
    bus: its samples would be rejected there (the SIL run does not see it: no bus)."""
    lo, hi = firmware_state_range()
    return [f"x{i + 1} ({name}): the region [{r[0]:g}, {r[1]:g}] reaches past [{lo:g}, "
            f"{hi:g}], the range the firmware accepts for a state on the bus "
            "(firmware/comm/rbfctl.dbc): the firmware rejects such samples; rescale the "
            "state (another unit) or widen that range"
            for i, (r, name) in enumerate(zip(regions, names, strict=True))
            if float(r[0]) < lo or float(r[1]) > hi]


def cycle_ms(period_s: float) -> int:
    """A period as DBC's GenMsgCycleTime: whole ms, at least 1 (a shorter period shows as 1;
    the message comment gives the exact one)."""
    return max(1, int(round(period_s * 1e3)))


def _set_cycles(db: Any, ts_s: float, divider: int) -> None:
    """Each message's GenMsgCycleTime from Ts; its comment gives the exact period."""
    for m in db.messages:
        every = 1 if m.name in PLANT_FRAMES else divider
        period = ts_s * every
        m.cycle_time = cycle_ms(period)
        attr = m.dbc.attributes.get("GenMsgCycleTime") if m.dbc is not None else None
        if attr is not None:
            attr.value = cycle_ms(period)
        note = (f"every control period, Ts = {ts_s * 1e3:g} ms" if every == 1 else
                f"every {every} control periods, {period * 1e3:g} ms")
        m.comment = f"{m.comment} ({note})" if m.comment else f"Sent {note}."


def design_dbc(units: dict[str, Any], u_range: tuple[float, float], plant: str,
               regions: Sequence[Region] | None = None, ts_s: float | None = None,
               telemetry_divider: int = 10) -> str:
    """The DBC text for a design whose meta.units is units: with regions (the states'), their
    signals' ranges (state_range); with ts_s, the messages' cycle times."""
    db = cantools.database.load_file(str(DBC))
    assert isinstance(db, cantools.database.can.Database)
    if ts_s is not None:
        _set_cycles(db, ts_s, telemetry_divider)
    states = units["states"]
    for i, st in enumerate(states):
        sig = db.get_message_by_name(f"PLANT_X{i + 1}").get_signal_by_name(f"X{i + 1}")
        sig.unit = st["unit"]
        sig.comment = f"{plant}: x{i + 1}, {st['name']} ({st['unit'] or 'no unit'})"
        if regions is not None:
            sig.minimum, sig.maximum = state_range(regions[i])
            sig.comment += f", region [{regions[i][0]:g}, {regions[i][1]:g}]"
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


def write_design_dbc(params: dict[str, Any], path: Path,
                     regions: Sequence[Region] | None = None) -> Path:
    """Write the design's DBC (params: its PARAMS.json, with meta.units and ts_s; regions:
    the plant's states' operating regions)."""
    from host_sim.sil.params import actuator_range
    divider = int(params.get("app", {}).get("telemetry_divider", 10))
    write_text_atomic(path, design_dbc(params["meta"]["units"], actuator_range(params),
                                       str(params["meta"]["plant"]), regions,
                                       float(params["ts_s"]), divider))
    return path
