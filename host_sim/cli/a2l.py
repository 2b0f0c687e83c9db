"""`python -m host_sim a2l`: the A2L file of a firmware ELF, from its DWARF."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from host_sim.cli.common import can_id
from host_sim.xcp import a2l, master


def add_parser(sub: Any) -> None:
    """The a2l command."""
    p = sub.add_parser("a2l", help="write the A2L file of a firmware ELF (from its DWARF)",
                       description="Write the ASAP2 (A2L) description of the firmware's XCP "
                                   "objects, read from the ELF's DWARF: measurements, "
                                   "calibration values with units and limits, the XCP on CAN "
                                   "block. `make` writes build/host/rbfctl.a2l, `make target` "
                                   "build/target/rbfctl.a2l.")
    p.add_argument("elf", help="build/host/firmware or build/target/rbfctl.elf")
    p.add_argument("-o", "--output", required=True, help="the .a2l file to write")
    p.add_argument("--cmd-id", type=can_id, default=master.ID_CMD, help="CAN_ID_MASTER (0x7F0)")
    p.add_argument("--res-id", type=can_id, default=master.ID_RES, help="CAN_ID_SLAVE (0x7F1)")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="BAUDRATE (1000000)")
    p.add_argument("--period-us", type=int, default=1000,
                   help="the DAQ event's cycle, the control period (1000 us)")
    p.add_argument("--params", metavar="PARAMS.json",
                   help="a design's PARAMS.json (python -m host_sim design): the units of "
                        "its plant instead of the paper plant's N and m/s")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Write the A2L of the ELF."""
    units = None
    if a.params:
        from host_sim.sil import params as params_mod
        meta = params_mod.load(a.params).get("meta") or {}
        units = meta.get("units") if isinstance(meta, dict) else None
        if not units:
            raise ValueError(f"{a.params}: no meta.units (write it with python -m host_sim "
                             "design, which records the plant's units there)")
    n = a2l.write(a.elf, a.output, a.cmd_id, a.res_id, a.bitrate, a.period_us, units)
    print(f"wrote {a.output}: {n} objects of {Path(a.elf).name}")
    return 0
