"""The firmware's XCP objects, found in an ELF's DWARF, and the A2L file written from them.

The XCP address space of the firmware is its app_t (firmware/app_xcp.h): an XCP address is
a byte offset into it. This module reads app_t's layout from the DWARF of an ELF
(pyelftools) -- the Linux build/host/firmware or the STM32F4 build/target/rbfctl.elf, whose
offsets differ -- and names the members the firmware's access table lets XCP read
(MEASUREMENT) or calibrate (CHARACTERISTIC, the working page `cal`). The same objects feed
`python -m host_sim xcp` and the monitor, so a name means the same address everywhere.

Units are the paper plant's, as in the DBC (u in N, S in m/s): the firmware does not know
its plant's units.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from elftools.elf.elffile import ELFFile

from host_sim import __version__

# (A2L type, struct format) by DWARF encoding and size
_TYPES = {
    ("float", 4): ("FLOAT32_IEEE", "f"), ("float", 8): ("FLOAT64_IEEE", "d"),
    ("unsigned", 1): ("UBYTE", "B"), ("unsigned", 2): ("UWORD", "H"),
    ("unsigned", 4): ("ULONG", "I"), ("unsigned", 8): ("A_UINT64", "Q"),
    ("signed", 1): ("SBYTE", "b"), ("signed", 2): ("SWORD", "h"),
    ("signed", 4): ("SLONG", "i"), ("signed", 8): ("A_INT64", "q"),
}
_ENCODING = {0x02: "unsigned", 0x04: "float", 0x05: "signed", 0x06: "signed", 0x07: "unsigned",
             0x08: "unsigned"}  # DW_ATE_boolean, float, signed, signed_char, unsigned, u_char


@dataclasses.dataclass(frozen=True)
class XcpObject:
    """One scalar the firmware lets XCP touch."""
    name: str        # A2L name
    path: str        # member of app_t, e.g. "ctl.theta_f[3]"
    address: int     # offset into app_t
    a2l_type: str    # FLOAT32_IEEE, ULONG, ...
    fmt: str         # struct format character, little-endian
    unit: str
    comment: str
    calibration: bool = False
    lower: float = -1e30
    upper: float = 1e30
    values: tuple[tuple[int, str], ...] = ()   # verbal conversion (the fault state)

    @property
    def size(self) -> int:
        """Bytes."""
        return {"f": 4, "d": 8, "B": 1, "b": 1, "H": 2, "h": 2, "I": 4, "i": 4, "Q": 8,
                "q": 8}[self.fmt]


# Measurements: (name, path, unit, comment); a path ending in [] is an array, one per element.
MEASUREMENTS: list[tuple[str, str, str, str]] = [
    ("S", "out.s", "m/s", "tracking error metric S (14)"),
    ("S_Delta", "out.s_delta", "m/s", "boundary-layer metric S_Delta (15)"),
    ("u", "u", "N", "command applied, after the actuator limits"),
    ("u_law", "out.u_law", "N", "command of the law (16) before the limits"),
    ("u_c", "out.u_c", "N", "adaptive term u_c (18)"),
    ("u_sw", "out.u_sw", "N", "switching term u_sw (19) as applied"),
    ("f_hat", "out.f_hat", "", "theta_f^T xi_f"),
    ("den", "out.den", "", "theta_g^T (xi_g + C), >= g_m"),
    ("ctl_flags", "out.flags", "", "CTL_FLAG_* of the last step"),
    ("status", "status", "", "PROTO_STATUS_* of the last command (FW_ACTUATOR's bits)"),
    ("fault_state", "state", "", "application state: running, waiting or stale"),
    ("x", "latest.x[]", "", "last sample's state x1..x4"),
    ("y_d", "yd[]", "", "reference y_d and its derivatives at the last sample"),
    ("theta_f", "ctl.theta_f[]", "", "f estimates (H weights, then the bias)"),
    ("theta_g", "ctl.theta_g[]", "", "g estimates (H weights, then the bias)"),
    ("t_ctl_us", "t_ctl_us", "us", "controller clock of the last controlled sample"),
    ("ticks", "ticks", "", "control periods"),
    ("controlled", "controlled", "", "periods that ran the controller"),
    ("stale_faults", "stale_faults", "", "entries into the stale fault"),
    ("recoveries", "recoveries", "", "exits from the stale fault"),
    ("restarts", "restarts", "", "plant restarts seen"),
    ("steps", "ctl.count.steps", "", "accepted controller steps"),
    ("rejected_nonfinite", "ctl.count.rejected_nonfinite", "", "samples rejected: NaN/Inf"),
    ("rejected_time", "ctl.count.rejected_time", "", "samples rejected: time not after"),
    ("numeric_faults", "ctl.count.numeric_faults", "", "steps whose law overflowed"),
    ("clamps_f", "ctl.count.clamps_f", "", "Omega_delta clamps of theta_f"),
    ("clamps_g", "ctl.count.clamps_g", "", "Omega_delta clamps of theta_g"),
    ("switching_steps", "ctl.count.switching_steps", "", "steps with u_sw applied"),
    ("mag_limited_steps", "ctl.count.mag_limited_steps", "", "steps at the magnitude limit"),
    ("slew_limited_steps", "ctl.count.slew_limited_steps", "", "steps at the slew limit"),
    ("frozen_steps", "ctl.count.frozen_steps", "", "steps the anti-windup held"),
    ("deadline_misses", "hal.deadline_misses", "", "periods the loop overran"),
    ("error_frames", "hal.error_frames", "", "CAN error frames seen"),
    ("tx_dropped", "hal.tx_dropped", "", "frames the driver could not queue"),
    ("xcp_commands", "xcp.stats.commands", "", "XCP commands answered"),
    ("xcp_errors", "xcp.stats.errors", "", "XCP error packets sent"),
    ("xcp_denied", "xcp.stats.denied", "", "XCP accesses outside the table refused"),
    ("xcp_bad_keys", "xcp.stats.bad_keys", "", "wrong XCP keys"),
    ("xcp_cal_writes", "xcp.stats.cal_writes", "", "DOWNLOADs accepted"),
    ("xcp_cal_refused", "xcp.stats.cal_refused", "", "DOWNLOADs and page switches refused"),
    ("xcp_daq_packets", "xcp.stats.daq_packets", "", "DAQ packets sent"),
    ("xcp_daq_overload", "xcp.stats.daq_overload", "", "DAQ packets that did not fit"),
    ("bus_load", "xcp.load_pct", "%", "worst-case bus load of the traffic and the running "
     "DAQ lists"),
    ("bus_base_bits", "xcp.cfg.base_bits_per_s", "bit/s", "worst-case bits/s of the traffic "
     "that is not DAQ"),
    ("bus_bitrate", "xcp.cfg.bitrate", "bit/s", "the bitrate the budget is computed for"),
    ("bus_max_load", "xcp.cfg.max_load_pct", "%", "the load DAQ may bring the total to"),
    ("cal_applied", "cal_applied", "", "calibrations that took effect"),
    ("cal_page", "cal_page", "", "page the controller runs on (0 reference, 1 working)"),
]

# Characteristics: (name, path, unit, comment, lower, upper)
CHARACTERISTICS: list[tuple[str, str, str, str, float, float]] = [
    ("lambda", "cal.lambda", "1/s", "error filter pole (14)", 0.0, 1e6),
    ("k_s", "cal.k_s", "1/s", "K_S of u_c (18)", 0.0, 1e6),
    ("phi", "cal.phi", "m/s", "boundary layer Phi (15)", 0.0, 1e6),
    ("s_lim", "cal.s_lim", "m/s", "switching threshold S_LIM > Phi (16)", 0.0, 1e6),
    ("d", "cal.d", "N", "disturbance bound D of u_c", 0.0, 1e6),
    ("d_f", "cal.d_f", "", "regressor error bound D_f (A5)", 0.0, 1e6),
    ("d_g", "cal.d_g", "", "regressor error bound D_g (A6)", 0.0, 1e6),
    ("u_min", "cal.u_min", "N", "actuator lower limit, < u_max", -1e6, 1e6),
    ("u_max", "cal.u_max", "N", "actuator upper limit, > 0", 0.0, 1e6),
    ("slew_per_s", "cal.slew_per_s", "N/s", "actuator slew-rate limit", 0.0, 1e9),
    ("u_safe", "cal.u_safe", "N", "safe output, in [u_min, u_max]", -1e6, 1e6),
    ("gamma_f", "cal.gamma_f[]", "", "adaptation gains of theta_f (17)", 0.0, 1e9),
    ("gamma_g", "cal.gamma_g[]", "", "adaptation gains of theta_g (17)", 0.0, 1e9),
]

FAULT_STATES = ((0, "RUNNING"), (1, "WAITING"), (2, "STALE"))


def _strip(die: Any) -> Any:
    while die.tag in ("DW_TAG_typedef", "DW_TAG_const_type", "DW_TAG_volatile_type"):
        die = die.get_DIE_from_attribute("DW_AT_type")
    return die


def _find_struct(elf_path: Path, name: str) -> Any:
    from elftools.common.exceptions import ELFError
    with open(elf_path, "rb") as fh:
        try:
            elf = ELFFile(fh)
        except ELFError as e:
            raise ValueError(f"{elf_path}: not a readable ELF ({e})") from None
        if not elf.has_dwarf_info():
            raise ValueError(f"{elf_path}: no DWARF (build it with -g)")
        for cu in elf.get_dwarf_info().iter_CUs():
            for die in cu.get_top_DIE().iter_children():
                at = die.attributes.get("DW_AT_name")
                if die.tag == "DW_TAG_typedef" and at is not None and at.value == name.encode():
                    return _Layout.of(_strip(die))
    raise ValueError(f"{elf_path}: no type {name} in its DWARF")


@dataclasses.dataclass
class _Layout:
    """A type: a base type (kind, size), an array (element, count) or a struct (members)."""
    size: int
    kind: str = ""
    element: _Layout | None = None
    count: int = 0
    members: dict[str, tuple[int, _Layout]] = dataclasses.field(default_factory=dict)

    @staticmethod
    def of(die: Any) -> _Layout:
        die = _strip(die)
        if die.tag == "DW_TAG_base_type":
            size = die.attributes["DW_AT_byte_size"].value
            return _Layout(size, _ENCODING.get(die.attributes["DW_AT_encoding"].value, "?"))
        if die.tag == "DW_TAG_enumeration_type":
            return _Layout(die.attributes["DW_AT_byte_size"].value, "unsigned")
        if die.tag == "DW_TAG_array_type":
            element = _Layout.of(die.get_DIE_from_attribute("DW_AT_type"))
            dims = []
            for sub in die.iter_children():
                if "DW_AT_count" in sub.attributes:
                    dims.append(sub.attributes["DW_AT_count"].value)
                elif "DW_AT_upper_bound" in sub.attributes:
                    dims.append(sub.attributes["DW_AT_upper_bound"].value + 1)
            for n in reversed(dims[1:]):  # inner dimensions first
                element = _Layout(element.size * n, element=element, count=n)
            return _Layout(element.size * dims[0], element=element, count=dims[0])
        if die.tag == "DW_TAG_structure_type":
            members = {}
            for m in die.iter_children():
                if m.tag != "DW_TAG_member":
                    continue
                loc = m.attributes["DW_AT_data_member_location"].value
                members[m.attributes["DW_AT_name"].value.decode()] = (
                    int(loc), _Layout.of(m.get_DIE_from_attribute("DW_AT_type")))
            return _Layout(die.attributes["DW_AT_byte_size"].value, members=members)
        size = die.attributes.get("DW_AT_byte_size")  # pointers, unions: not for XCP
        return _Layout(size.value if size is not None else 0, "opaque")

    def member(self, path: str) -> tuple[int, _Layout]:
        """Offset and layout of a dotted member path ("out.s", "ctl.count.steps")."""
        off, lay = 0, self
        for part in path.split("."):
            if part not in lay.members:
                raise ValueError(f"app_t has no member {path!r} (at {part!r})")
            o, lay = lay.members[part]
            off += o
        return off, lay


def member(elf: str | Path, path: str) -> int:
    """The offset of any member of app_t in elf (also those outside the access table)."""
    return _find_struct(Path(elf), "app_t").member(path)[0]


def plant_units(units: dict[str, Any] | None) -> dict[str, str]:
    """The tables' units ("N" the input's, "m/s" S's) replaced by a design's (PARAMS.json's
    meta.units, host_sim.design.design_dbc.signal_units); none given: the paper plant's."""
    if not units:
        return {}
    u, s = str(units["input"]["unit"]), str(units["S"])
    return {"N": u, "N/s": f"{u}/s" if u else "1/s", "m/s": s}


def objects(elf: str | Path, units: dict[str, Any] | None = None) -> dict[str, XcpObject]:
    """Every object of MEASUREMENTS and CHARACTERISTICS, by A2L name, as laid out in elf;
    units: a design's meta.units (plant_units), for its plant's own units."""
    app = _find_struct(Path(elf), "app_t")
    out: dict[str, XcpObject] = {}
    swap = plant_units(units)

    def add(name: str, path: str, unit: str, comment: str, cal: bool, lo: float, hi: float,
            values: tuple = ()) -> None:
        base = path[:-2] if path.endswith("[]") else path
        off, lay = app.member(base)
        items = [(name, path, off, lay)]
        if path.endswith("[]"):
            assert lay.element is not None
            items = [(f"{name}_{i}", f"{base}[{i}]", off + i * lay.element.size, lay.element)
                     for i in range(lay.count)]
        for n, p, o, el in items:
            a2l_type, fmt = _TYPES[(el.kind, el.size)]
            out[n] = XcpObject(n, p, o, a2l_type, fmt, swap.get(unit, unit), comment, cal, lo,
                               hi, values)

    for name, path, unit, comment in MEASUREMENTS:
        add(name, path, unit, comment, False, -1e30, 1e30,
            FAULT_STATES if name == "fault_state" else ())
    for name, path, unit, comment, lo, hi in CHARACTERISTICS:
        if name == "d" and units:  # D bounds a term of x_n' (u_c's numerator): x_n's unit / s
            unit = f"{units['S']}/s"
        add(name, path, unit, comment, True, lo, hi)
    return out


def _compu_name(unit: str) -> str:
    """An A2L identifier for the unit's conversion method (letters, digits and _ only)."""
    if not unit:
        return "CM_IDENT"
    text = unit.replace("/", "_per_").replace("^", "").replace(" ", "_")
    return "CM_" + "".join(c if (c.isascii() and (c.isalnum() or c == "_")) else "_"
                           for c in text)


def write(elf: str | Path, out: str | Path, can_id_cmd: int = 0x7F0, can_id_res: int = 0x7F1,
          bitrate: int = 1_000_000, period_us: int = 1000,
          units: dict[str, Any] | None = None) -> int:
    """Write the A2L of elf to out (atomically); returns the number of objects. units: a
    design's meta.units, for the plant's own units (plant_units)."""
    from host_sim.support.atomic import write_text_atomic
    objs = objects(elf, units)
    unit_names = sorted({o.unit for o in objs.values()})
    lines = [
        "ASAP2_VERSION 1 71",
        f'/begin PROJECT rbfctl "switching robust adaptive RBF controller, firmware {__version__}"',
        f'  /begin HEADER "generated by python -m host_sim a2l from {Path(elf).name}"',
        f'    VERSION "{__version__}"',
        "  /end HEADER",
        '  /begin MODULE rbfctl "XCP address = byte offset into the firmware\'s app_t"',
        '    /begin MOD_COMMON ""',
        "      BYTE_ORDER MSB_LAST",
        "      ALIGNMENT_BYTE 1",
        "      ALIGNMENT_WORD 1",
        "      ALIGNMENT_LONG 1",
        "      ALIGNMENT_FLOAT32_IEEE 1",
        "      ALIGNMENT_FLOAT64_IEEE 1",
        "    /end MOD_COMMON",
        "    /begin IF_DATA XCP",
        "      /begin PROTOCOL_LAYER 0x0100 1000 1000 0 0 0 0 0 8 8 BYTE_ORDER_MSB_LAST "
        "ADDRESS_GRANULARITY_BYTE",
        "        OPTIONAL_CMD GET_COMM_MODE_INFO",
        "        OPTIONAL_CMD GET_ID",
        "        OPTIONAL_CMD GET_SEED",
        "        OPTIONAL_CMD UNLOCK",
        "        OPTIONAL_CMD SET_MTA",
        "        OPTIONAL_CMD UPLOAD",
        "        OPTIONAL_CMD SHORT_UPLOAD",
        "        OPTIONAL_CMD DOWNLOAD",
        "        OPTIONAL_CMD SET_CAL_PAGE",
        "        OPTIONAL_CMD GET_CAL_PAGE",
        "        OPTIONAL_CMD GET_DAQ_CLOCK",
        "        OPTIONAL_CMD GET_DAQ_PROCESSOR_INFO",
        "        OPTIONAL_CMD GET_DAQ_RESOLUTION_INFO",
        "        OPTIONAL_CMD FREE_DAQ",
        "        OPTIONAL_CMD ALLOC_DAQ",
        "        OPTIONAL_CMD ALLOC_ODT",
        "        OPTIONAL_CMD ALLOC_ODT_ENTRY",
        "      /end PROTOCOL_LAYER",
        "      /begin DAQ DYNAMIC 4 1 0 OPTIMISATION_TYPE_DEFAULT ADDRESS_EXTENSION_FREE "
        "IDENTIFICATION_FIELD_TYPE_ABSOLUTE GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE 7 "
        "NO_OVERLOAD_INDICATION",
        "        /begin TIMESTAMP_SUPPORTED 1 SIZE_DWORD UNIT_1US TIMESTAMP_FIXED",
        "        /end TIMESTAMP_SUPPORTED",
        f'        /begin EVENT "control period" "ctl" 0 DAQ 4 {period_us} 3 0',
        "        /end EVENT",
        "      /end DAQ",
        "      /begin XCP_ON_CAN 0x0100",
        f"        CAN_ID_MASTER 0x{can_id_cmd:X}",
        f"        CAN_ID_SLAVE 0x{can_id_res:X}",
        f"        BAUDRATE {bitrate}",
        "        MAX_DLC_REQUIRED",
        "      /end XCP_ON_CAN",
        "    /end IF_DATA",
    ]
    for u in unit_names:
        lines += [f'    /begin COMPU_METHOD {_compu_name(u)} "{u or "no unit"}" IDENTICAL '
                  f'"%.6" "{u}"', "    /end COMPU_METHOD"]
    lines += ['    /begin COMPU_METHOD CM_FAULT_STATE "application state" TAB_VERB "%.0" ""',
              "      COMPU_TAB_REF VT_FAULT_STATE", "    /end COMPU_METHOD",
              '    /begin COMPU_VTAB VT_FAULT_STATE "application state" TAB_VERB '
              f"{len(FAULT_STATES)}",
              *[f'      {v} "{s}"' for v, s in FAULT_STATES], "    /end COMPU_VTAB"]
    layouts = sorted({o.a2l_type for o in objs.values() if o.calibration})
    for t in layouts:
        lines += [f"    /begin RECORD_LAYOUT RL_{t} FNC_VALUES 1 {t} ROW_DIR DIRECT",
                  "    /end RECORD_LAYOUT"]
    for o in objs.values():
        conv = "CM_FAULT_STATE" if o.values else _compu_name(o.unit)
        if o.calibration:
            lines += [f'    /begin CHARACTERISTIC {o.name} "{o.comment} ({o.path})" VALUE '
                      f"0x{o.address:X} RL_{o.a2l_type} 0 {conv} {o.lower:g} {o.upper:g}",
                      "    /end CHARACTERISTIC"]
        else:
            lo, hi = _type_limits(o)
            lines += [f'    /begin MEASUREMENT {o.name} "{o.comment} ({o.path})" {o.a2l_type} '
                      f"{conv} 0 0 {lo:g} {hi:g}",
                      f"      ECU_ADDRESS 0x{o.address:X}", "    /end MEASUREMENT"]
    lines += ["  /end MODULE", "/end PROJECT", ""]
    write_text_atomic(Path(out), "\n".join(lines))
    return len(objs)


def _type_limits(o: XcpObject) -> tuple[float, float]:
    if o.fmt in "fd":
        return -1e30, 1e30
    bits = 8 * o.size
    if o.fmt.isupper():
        return 0.0, float(2 ** bits - 1)
    return float(-(2 ** (bits - 1))), float(2 ** (bits - 1) - 1)
