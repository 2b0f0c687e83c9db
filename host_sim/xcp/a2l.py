"""The firmware's XCP objects, found in an ELF's symbols and DWARF (pyelftools).

The XCP address space is the application, the HALs' global `app_t rbfctl_app`
(firmware/app_xcp.h): a member's XCP address is rbfctl_app's ELF address plus the member's
offset, so a2ltool --update finds every object again by its SYMBOL_LINK ("rbfctl_app.out.s",
"rbfctl_app.latest.x[0]"). app_t's layout comes from the DWARF of the Linux
build/host/firmware or the STM32F4 build/target/rbfctl.elf (they differ); the objects are
the members the access table lets XCP read (MEASUREMENT) or calibrate (CHARACTERISTIC, the
working page `cal`). The image also says its build identity (rbfctl_epk, the A2L's EPK), its
access table (app_xcp_objects) and, on the MCU, its configuration (fw_config). The same
objects feed `python -m host_sim xcp` and the monitor; the A2L text is a2l_write.py's.
Units are the paper plant's, as in the DBC; a design's PARAMS.json brings its own.
"""
from __future__ import annotations

import dataclasses
import functools
import struct
from pathlib import Path
from typing import Any

from elftools.elf.elffile import ELFFile

APP_SYMBOL = "rbfctl_app"          # the HALs' global app_t
EPK_SYMBOL = "rbfctl_epk"          # the image's build identity, a const string
TABLE_SYMBOL = "app_xcp_objects"   # the access table, xcp_object_t[]
TABLE_COUNT_SYMBOL = "app_xcp_n_objects"
CONFIG_SYMBOL = "fw_config"        # the MCU image's compiled-in app_config_t
ACCESS_READ, ACCESS_CAL = 0x01, 0x02   # xcp.h XCP_ACCESS_*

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
    """One object the firmware lets XCP touch: a scalar, or a byte string (the EPK)."""
    name: str        # A2L name
    path: str        # member of app_t, e.g. "ctl.theta_f[3]"
    address: int     # XCP address: rbfctl_app's ELF address + the member's offset
    a2l_type: str    # FLOAT32_IEEE, ULONG, ... (of each element)
    fmt: str         # struct format, little-endian: "f", "I", ... or "48s" for 48 bytes
    unit: str
    comment: str
    calibration: bool = False
    lower: float = -1e30
    upper: float = 1e30
    values: tuple[tuple[int, str], ...] = ()   # verbal conversion (the fault state)
    count: int = 1   # elements (MATRIX_DIM) of a byte string, 1 for a scalar

    @property
    def size(self) -> int:
        """Bytes."""
        return struct.calcsize("<" + self.fmt)

    @property
    def symbol(self) -> str:
        """The A2L SYMBOL_LINK: the ELF symbol and member path ("rbfctl_app.latest.x[0]")."""
        return f"{APP_SYMBOL}.{self.path}"

    @property
    def integer(self) -> bool:
        """An integer type (exact limits, no decimals)."""
        return self.fmt[-1] not in "fd"


# Measurements: (name, path, unit, comment); a path ending in [] is an array, one per element.
# Unit "x": each element in its state's unit (the DBC's PLANT_X1..X4, or a design's).
MEASUREMENTS: list[tuple[str, str, str, str]] = [
    ("S", "out.s", "m/s", "tracking error metric S (14)"),
    ("S_Delta", "out.s_delta", "m/s", "boundary-layer metric S_Delta (15)"),
    ("u", "u", "N", "command applied, after the actuator limits"),
    ("u_ctl", "out.u", "N", "the controller's command of its last step, after the limits"),
    ("u_law", "out.u_law", "N", "command of the law (16) before the limits"),
    ("u_c", "out.u_c", "N", "adaptive term u_c (18)"),
    ("u_sw", "out.u_sw", "N", "switching term u_sw (19) as applied"),
    ("f_hat", "out.f_hat", "", "theta_f^T xi_f"),
    ("den", "out.den", "", "theta_g^T (xi_g + C), >= g_m"),
    ("ctl_flags", "out.flags", "", "CTL_FLAG_* of the last step"),
    ("status", "status", "", "PROTO_STATUS_* of the last command (FW_ACTUATOR's bits)"),
    ("fault_state", "state", "", "application state: running, waiting or stale"),
    ("x", "latest.x[]", "x", "last sample's state x1..x4"),
    ("y_d", "yd[]", "x", "reference y_d and its derivatives at the last sample"),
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
    ("rx_samples", "rx.stats.samples", "", "complete plant samples accepted"),
    ("rx_bad_crc", "rx.stats.bad_crc", "", "plant frames refused: CRC mismatch"),
    ("rx_bad_counter", "rx.stats.bad_counter", "", "plant frames refused: counter or repeat"),
    ("rx_bad_length", "rx.stats.bad_length", "", "plant frames refused: length not 8"),
    ("rx_bad_value", "rx.stats.bad_value", "", "plant frames refused: value or NStates"),
    ("rx_unknown_id", "rx.stats.unknown_id", "", "frames of no plant frame of this order"),
    ("rx_incomplete", "rx.stats.incomplete", "", "samples abandoned with parts missing"),
    ("deadline_misses", "hal.deadline_misses", "", "periods the loop overran"),
    ("error_frames", "hal.error_frames", "", "CAN error frames seen"),
    ("tx_dropped", "hal.tx_dropped", "", "frames the driver could not queue"),
    ("xcp_commands", "xcp.stats.commands", "", "XCP commands answered"),
    ("xcp_errors", "xcp.stats.errors", "", "XCP error packets sent"),
    ("xcp_denied", "xcp.stats.denied", "", "XCP accesses outside the table refused"),
    ("xcp_bad_keys", "xcp.stats.bad_keys", "", "wrong XCP keys"),
    ("xcp_unlocks", "xcp.stats.unlocks", "", "XCP resources unlocked"),
    ("xcp_cal_writes", "xcp.stats.cal_writes", "", "DOWNLOADs accepted"),
    ("xcp_cal_refused", "xcp.stats.cal_refused", "", "DOWNLOADs and page switches refused"),
    ("xcp_daq_packets", "xcp.stats.daq_packets", "", "DAQ packets sent"),
    ("xcp_daq_overload", "xcp.stats.daq_overload", "", "DAQ packets that did not fit"),
    ("bus_load", "xcp.load_pct", "%", "worst-case bus load of the traffic and the running "
     "DAQ lists"),
    ("bus_base_bits", "xcp.cfg.base_bits_per_s", "bit/s", "worst-case bits/s but DAQ's"),
    ("bus_bitrate", "xcp.cfg.bitrate", "bit/s", "the bitrate the budget is computed for"),
    ("bus_max_load", "xcp.cfg.max_load_pct", "%", "the load DAQ may bring the total to"),
    ("cal_applied", "cal_applied", "", "calibrations that took effect"),
    ("cal_page", "cal_page", "", "page the controller runs on (0 reference, 1 working)"),
    ("epk", "epk", "", "the image's build identity (the A2L's EPK), NUL-padded ASCII"),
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


def _strip(die: Any) -> Any:
    while die.tag in ("DW_TAG_typedef", "DW_TAG_const_type", "DW_TAG_volatile_type"):
        die = die.get_DIE_from_attribute("DW_AT_type")
    return die


def _open(fh: Any, elf_path: Path) -> ELFFile:
    from elftools.common.exceptions import ELFError
    try:
        return ELFFile(fh)
    except ELFError as e:
        raise ValueError(f"{elf_path}: not a readable ELF ({e})") from None


@functools.lru_cache(maxsize=32)
def _structs(elf_path: Path, mtime_ns: int, names: tuple[str, ...]) -> dict[str, _Layout]:
    """The typedef'd structs of names in the ELF's DWARF (one pass over the units)."""
    found: dict[str, _Layout] = {}
    with open(elf_path, "rb") as fh:
        elf = _open(fh, elf_path)
        if not elf.has_dwarf_info():
            raise ValueError(f"{elf_path}: no DWARF (build it with -g)")
        for cu in elf.get_dwarf_info().iter_CUs():
            for die in cu.get_top_DIE().iter_children():
                at = die.attributes.get("DW_AT_name")
                name = at.value.decode() if at is not None else ""
                if die.tag == "DW_TAG_typedef" and name in names and name not in found:
                    found[name] = _Layout.of(_strip(die))
            if len(found) == len(names):
                break
    return found


def _find_struct(elf_path: Path, name: str) -> _Layout:
    """The layout of the typedef'd struct name in the ELF's DWARF."""
    got = _structs(Path(elf_path).resolve(), Path(elf_path).stat().st_mtime_ns, (name,))
    if name not in got:
        raise ValueError(f"{elf_path}: no type {name} in its DWARF")
    return got[name]


def _symbol(elf_path: Path, name: str) -> tuple[int, bytes | None] | None:
    """A symbol's address and, where the image holds them, its bytes (None for .bss); None
    when the ELF has no such symbol, or is position-independent (its addresses are not the
    running ones: the slave then counts from app_t's first byte, as with no symbol)."""
    with open(elf_path, "rb") as fh:
        elf = _open(fh, elf_path)
        tab: Any = elf.get_section_by_name(".symtab")
        syms = tab.get_symbol_by_name(name) if tab is not None else None
        if not syms or elf["e_type"] == "ET_DYN":
            return None
        sym = syms[0]
        addr, size = int(sym["st_value"]), int(sym["st_size"])
        for sec in elf.iter_sections():
            lo = int(sec["sh_addr"])
            if sec["sh_flags"] & 0x2 and lo <= addr < lo + int(sec["sh_size"]):  # SHF_ALLOC
                if sec["sh_type"] == "SHT_NOBITS":
                    return addr, None
                return addr, sec.data()[addr - lo:addr - lo + size]
        return addr, None


@dataclasses.dataclass(frozen=True)
class Image:
    """What an ELF says of itself for XCP."""
    base: int                 # XCP address of app_t's first byte (rbfctl_app's ELF address)
    epk: str | None           # the build identity (rbfctl_epk), None if the image has none
    epk_address: int | None   # XCP address of app_t.epk, where the slave shows it
    cal_address: int          # the calibration region (the working page app_t.cal)
    cal_size: int
    table: tuple[tuple[int, int, int], ...]  # the access table: (offset, size, access)


def image(elf: str | Path) -> Image:
    """The XCP facts of an image: its base, EPK, calibration region and access table."""
    path = Path(elf)
    app = _find_struct(path, "app_t")
    sym = _symbol(path, APP_SYMBOL)
    base = sym[0] if sym is not None else 0  # an older or PIE image: offsets
    if base >= 1 << 32:
        raise ValueError(f"{path}: {APP_SYMBOL} at 0x{base:X}, above 4 GiB: XCP addresses are "
                         "32 bits (link the firmware non-PIE)")
    epk_sym = _symbol(path, EPK_SYMBOL)
    epk = None
    if epk_sym is not None and epk_sym[1] is not None:
        epk = epk_sym[1].split(b"\0", 1)[0].decode("ascii")
    epk_addr = base + app.member("epk")[0] if "epk" in app.members else None
    cal_off, cal = app.member("cal")
    return Image(base, epk, epk_addr, base + cal_off, cal.size, _table(path))


def _table(path: Path) -> tuple[tuple[int, int, int], ...]:
    """The firmware's access table, read from the image (empty if it does not export it):
    as many entries as app_xcp_objects holds (app_xcp_n_objects, where the linker kept it,
    must say the same)."""
    rows, count = _symbol(path, TABLE_SYMBOL), _symbol(path, TABLE_COUNT_SYMBOL)
    if rows is None or rows[1] is None:
        return ()
    entry = _find_struct(path, "xcp_object_t")
    n = len(rows[1]) // entry.size
    if count is not None and count[1] is not None:
        assert int.from_bytes(count[1][:2], "little") == n, f"{path}: {TABLE_COUNT_SYMBOL}"
    out = []
    for i in range(n):
        raw = rows[1][i * entry.size:(i + 1) * entry.size]
        f = {k: int.from_bytes(raw[o:o + lay.size], "little")
             for k, (o, lay) in entry.members.items()}
        out.append((f["addr"], f["size"], f["access"]))
    return tuple(out)


def config_period_s(elf: str | Path) -> float | None:
    """The control period Ts of the configuration compiled into the image (the MCU's
    fw_config), None for an image that reads its configuration at start (Linux)."""
    path = Path(elf)
    sym = _symbol(path, CONFIG_SYMBOL)
    if sym is None or sym[1] is None:
        return None
    off, lay = _find_struct(path, "app_config_t").member("ctl.ts_s")
    return float(struct.unpack("<" + _TYPES[(lay.kind, lay.size)][1],
                               sym[1][off:off + lay.size])[0])


def member(elf: str | Path, path: str) -> int:
    """The XCP address of any member of app_t in elf (also those outside the access table)."""
    return image(elf).base + _find_struct(Path(elf), "app_t").member(path)[0]


def plant_units(units: dict[str, Any] | None) -> dict[str, str]:
    """The tables' units ("N" the input's, "m/s" S's) replaced by a design's (PARAMS.json's
    meta.units, host_sim.design.design_dbc.signal_units); none given: the paper plant's."""
    if not units:
        return {}
    u, s = str(units["input"]["unit"]), str(units["S"])
    return {"N": u, "N/s": f"{u}/s" if u else "1/s", "m/s": s}


def state_units(units: dict[str, Any] | None) -> list[str]:
    """The units of x1..x4: a design's (meta.units.states, "" past its order), else the
    DBC's PLANT_X1..PLANT_X4 signals (the paper plant's)."""
    if units:
        given = [str(s["unit"]) for s in units["states"]]
        return (given + [""] * 4)[:4]
    import cantools

    from host_sim.support.paths import DBC
    db: Any = cantools.database.load_file(str(DBC))
    return [db.get_message_by_name(f"PLANT_X{i}").get_signal_by_name(f"X{i}").unit or ""
            for i in range(1, 5)]


def objects(elf: str | Path, units: dict[str, Any] | None = None) -> dict[str, XcpObject]:
    """Every object of MEASUREMENTS and CHARACTERISTICS, by A2L name, as laid out in elf, at
    its XCP address; units: a design's meta.units (plant_units), for its plant's own units."""
    app = _find_struct(Path(elf), "app_t")
    base = image(elf).base
    out: dict[str, XcpObject] = {}
    swap = plant_units(units)
    xs = state_units(units) + [""] * 8  # y_d^(i) has x_(i+1)'s unit; none past x4

    def add(name: str, path: str, unit: str, comment: str, cal: bool, lo: float, hi: float,
            values: tuple = ()) -> None:
        base_path = path[:-2] if path.endswith("[]") else path
        off, lay = app.member(base_path)
        if name == "epk":  # a byte string: one object of MATRIX_DIM chars
            assert lay.element is not None and lay.element.size == 1
            out[name] = XcpObject(name, path, base + off, _TYPES[(lay.element.kind, 1)][0],
                                  f"{lay.count}s", unit, comment, count=lay.count)
            return
        items = [(name, path, off, lay, swap.get(unit, unit))]
        if path.endswith("[]"):
            assert lay.element is not None
            items = [(f"{name}_{i}", f"{base_path}[{i}]", off + i * lay.element.size,
                      lay.element, xs[i] if unit == "x" else swap.get(unit, unit))
                     for i in range(lay.count)]
        for n, p, o, el, un in items:
            a2l_type, fmt = _TYPES[(el.kind, el.size)]
            out[n] = XcpObject(n, p, base + o, a2l_type, fmt, un, comment, cal, lo, hi, values)

    for name, path, unit, comment in MEASUREMENTS:
        add(name, path, unit, comment, False, -1e30, 1e30,
            FAULT_STATES if name == "fault_state" else ())
    for name, path, unit, comment, lo, hi in CHARACTERISTICS:
        if name == "d" and units:  # D bounds a term of x_n' (u_c's numerator): x_n's unit / s
            unit = f"{units['S']}/s"
        add(name, path, unit, comment, True, lo, hi)
    return out

