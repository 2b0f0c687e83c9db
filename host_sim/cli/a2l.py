"""`python -m host_sim a2l`: the A2L file of a firmware ELF, from its symbols and DWARF."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from host_sim.cli.common import can_id
from host_sim.xcp import a2l, a2l_write, a2l_xcp, master


def add_parser(sub: Any) -> None:
    """The a2l command."""
    p = sub.add_parser("a2l", help="write the A2L file of a firmware ELF (from its DWARF)",
                       description="Write the ASAP2 (A2L) description of the firmware's XCP "
                                   "objects, read from the ELF's symbols and DWARF: "
                                   "measurements, calibration values with units and limits, "
                                   "the EPK, the calibration pages, the XCP on CAN block and "
                                   "its A2ML. `make` writes build/host/rbfctl.a2l, `make "
                                   "target` build/target/rbfctl.a2l.")
    p.add_argument("elf", help="build/host/firmware or build/target/rbfctl.elf")
    p.add_argument("-o", "--output", required=True, help="the .a2l file to write")
    p.add_argument("--cmd-id", type=can_id, default=master.ID_CMD, help="CAN_ID_MASTER (0x7F0)")
    p.add_argument("--res-id", type=can_id, default=master.ID_RES, help="CAN_ID_SLAVE (0x7F1)")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="BAUDRATE (1000000)")
    p.add_argument("--params", metavar="PARAMS.json",
                   help="the configuration the image runs: its ts_s is the DAQ event's cycle, "
                        "and a design's meta.units (python -m host_sim design) the units of "
                        "its plant instead of the paper plant's N and m/s")
    p.add_argument("--period-us", type=float,
                   help="the DAQ event's cycle in us, over --params (default: the "
                        "PARAMS.json's ts_s, else the configuration compiled into the image, "
                        "else 1000)")
    p.add_argument("--seed-key-dll", default=a2l_xcp.SEED_KEY_DLL,
                   help="the seed & key library CANape and INCA load "
                        f"({a2l_xcp.SEED_KEY_DLL})")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Write the A2L of the ELF."""
    units, period_s = None, None
    if a.params:
        from host_sim.sil import params as params_mod
        p = params_mod.load(a.params, firmware_check=False)
        period_s = float(p["ts_s"])
        meta = p.get("meta") or {}
        units = meta.get("units") if isinstance(meta, dict) else None
    if a.period_us is not None:
        if not a.period_us > 0:
            raise ValueError(f"--period-us {a.period_us:g}: the period must be positive")
        period_s = a.period_us * 1e-6
    if period_s is None:
        period_s = a2l.config_period_s(a.elf) or a2l_write.DEFAULT_PERIOD_S
    n = a2l_write.write(a.elf, a.output, a.cmd_id, a.res_id, a.bitrate, period_s, units,
                        a.seed_key_dll)
    cycle, unit = a2l_xcp.event_cycle(period_s)
    print(f"wrote {a.output}: {n} objects of {Path(a.elf).name}, the event every "
          f"{cycle} x {a2l_xcp.TIME_UNITS[unit][0][5:].lower()}")
    return 0
