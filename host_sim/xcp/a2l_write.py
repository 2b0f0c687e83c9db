"""The A2L file (ASAP2 1.71) of a firmware ELF: its XCP objects (host_sim.xcp.a2l) at their
ELF addresses with a SYMBOL_LINK each, the EPK and the calibration segment in MOD_PAR, and
the XCP blocks with their A2ML (host_sim.xcp.a2l_xcp).

What a2ltool --check --strict, CANape and INCA ask of it: identifiers of letters, digits and
_ only; integer limits written exactly; a display format with a width; every IF_DATA typed
by the A2ML in the file. tests/py/test_a2l_tools.py runs a2ltool on both images' files.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from host_sim import __version__
from host_sim.xcp import a2l, a2l_xcp
from host_sim.xcp.a2l_xcp import quote

DEFAULT_PERIOD_S = 1e-3   # the paper's Ts, when neither a PARAMS.json nor the image says


def _chars(text: str) -> str:
    t = text.replace("/", "_per_").replace("%", "pct").replace("^", "").replace(" ", "_")
    return "".join(c if c.isascii() and (c.isalnum() or c == "_") else "_" for c in t)


def ident(text: str) -> str:
    """An ASAP2 identifier from text: letters, digits and _ only, not starting with a digit
    ("m/s" -> "m_per_s", "%" -> "pct", "m/s^2" -> "m_per_s2", "1/s" -> "_1_per_s")."""
    t = _chars(text)
    return t if t and not t[0].isdigit() else "_" + t


def compu_name(unit: str, integer: bool = False) -> str:
    """The name of the conversion method of a unit (CM_IDENT: none; CM_1_per_s), for floats
    or integers (CM_INT, CM_us_INT: no decimals)."""
    base = "CM_" + _chars(unit) if unit else ("CM_INT" if integer else "CM_IDENT")
    return base + "_INT" if integer and unit else base


def type_limits(o: a2l.XcpObject) -> tuple[int | float, int | float]:
    """A measurement's limits: its type's whole range, integers exactly."""
    if not o.integer:
        return -1e30, 1e30
    if o.values:  # an enumeration: its values' range
        return min(v for v, _ in o.values), max(v for v, _ in o.values)
    bits = 8 * (o.size // o.count)
    if o.a2l_type.startswith(("U", "A_UINT")):
        return 0, 2 ** bits - 1
    return -(2 ** (bits - 1)), 2 ** (bits - 1) - 1


def _num(v: int | float) -> str:
    """A number as the A2L holds it: an integer exactly, a float to its last digit."""
    return str(v) if isinstance(v, int) else repr(float(v))


def _cpu(elf: Path) -> str:
    from elftools.elf.elffile import ELFFile
    with open(elf, "rb") as fh:
        machine = ELFFile(fh)["e_machine"]
    return {"EM_ARM": "ARM Cortex-M4 (STM32F405)", "EM_X86_64": "x86-64 Linux"}.get(
        machine, machine)


def _compu_methods(objs: dict[str, a2l.XcpObject]) -> list[str]:
    """One IDENTICAL conversion per (unit, integer or not), the fault state's verbal table;
    the format's width fits the type's whole range (%11.0 for a ULONG's 10 digits)."""
    widths: dict[tuple[str, bool], int] = {}
    for o in objs.values():
        if o.values:
            continue
        lo, hi = type_limits(o)
        w = max(len(str(lo)), len(str(hi))) if o.integer else 12
        key = (o.unit, o.integer)
        widths[key] = max(widths.get(key, 0), w)
    lines = []
    for (unit, integer), w in sorted(widths.items()):
        fmt = f"%{w}.0" if integer else f"%{w}.6"
        lines += [f"    /begin COMPU_METHOD {compu_name(unit, integer)} "
                  f"{quote(unit or 'no unit')} IDENTICAL {quote(fmt)} {quote(unit)}",
                  "    /end COMPU_METHOD"]
    lines += ['    /begin COMPU_METHOD CM_FAULT_STATE "application state" TAB_VERB "%1.0" ""',
              "      COMPU_TAB_REF VT_FAULT_STATE", "    /end COMPU_METHOD",
              '    /begin COMPU_VTAB VT_FAULT_STATE "application state" TAB_VERB '
              f"{len(a2l.FAULT_STATES)}",
              *[f"      {v} {quote(s)}" for v, s in a2l.FAULT_STATES], "    /end COMPU_VTAB"]
    return lines


def _mod_par(elf: Path, im: a2l.Image) -> list[str]:
    """MOD_PAR: the image's EPK and where the slave shows it, the calibration segment."""
    lines = ['    /begin MOD_PAR "the firmware image"', f"      VERSION {quote(__version__)}",
             '      ECU "rbfctl"', f"      CPU_TYPE {quote(_cpu(elf))}"]
    if im.epk is not None and im.epk_address is not None:
        lines += [f"      ADDR_EPK 0x{im.epk_address:X}", f"      EPK {quote(im.epk)}"]
    lines += ['      /begin MEMORY_SEGMENT cal "calibration: page 1 working (RAM), page 0 '
              'reference (the configuration)" DATA RAM INTERN '
              f"0x{im.cal_address:X} 0x{im.cal_size:X} -1 -1 -1 -1 -1",
              *a2l_xcp.segment_if_data(), "      /end MEMORY_SEGMENT", "    /end MOD_PAR"]
    return lines


def _object(o: a2l.XcpObject) -> list[str]:
    """A MEASUREMENT or CHARACTERISTIC with its address and SYMBOL_LINK."""
    long = quote(f"{o.comment} ({o.path})")
    conv = "CM_FAULT_STATE" if o.values else compu_name(o.unit, o.integer)
    link = f"      SYMBOL_LINK {quote(o.symbol)} 0"
    if o.calibration:
        return [f"    /begin CHARACTERISTIC {o.name} {long} VALUE 0x{o.address:X} "
                f"RL_{o.a2l_type} 0 {conv} {_num(o.lower)} {_num(o.upper)}", link,
                "    /end CHARACTERISTIC"]
    lo, hi = type_limits(o)
    return [f"    /begin MEASUREMENT {o.name} {long} {o.a2l_type} {conv} 0 0 {_num(lo)} "
            f"{_num(hi)}", f"      ECU_ADDRESS 0x{o.address:X}", link,
            *([f"      MATRIX_DIM {o.count}"] if o.count > 1 else []), "    /end MEASUREMENT"]


def write(elf: str | Path, out: str | Path, can_id_cmd: int = 0x7F0, can_id_res: int = 0x7F1,
          bitrate: int = 1_000_000, period_s: float = DEFAULT_PERIOD_S,
          units: dict[str, Any] | None = None,
          seed_key_dll: str = a2l_xcp.SEED_KEY_DLL) -> int:
    """Write the A2L of elf to out (atomically); returns the number of objects. period_s:
    the control period (the DAQ event's cycle); units: a design's meta.units, for the
    plant's own units (a2l.plant_units); seed_key_dll: the seed & key library's file name
    that CANape and INCA load (SEED_AND_KEY_EXTERNAL_FUNCTION)."""
    from host_sim.support.atomic import write_text_atomic
    elf = Path(elf)
    objs = a2l.objects(elf, units)
    im = a2l.image(elf)
    lines = [
        "ASAP2_VERSION 1 71",
        f'/begin PROJECT rbfctl "switching robust adaptive RBF controller, firmware {__version__}"',
        f"  /begin HEADER {quote(f'generated by python -m host_sim a2l from {elf.name}')}",
        f"    VERSION {quote(__version__)}",
        "  /end HEADER",
        f"  /begin MODULE rbfctl {quote(f'XCP address: {a2l.APP_SYMBOL} + the member offset')}",
        *a2l_xcp.a2ml(),
        *_mod_par(elf, im),
        '    /begin MOD_COMMON ""',
        "      BYTE_ORDER MSB_LAST",
        "      ALIGNMENT_BYTE 1",
        "      ALIGNMENT_WORD 1",
        "      ALIGNMENT_LONG 1",
        "      ALIGNMENT_INT64 1",
        "      ALIGNMENT_FLOAT32_IEEE 1",
        "      ALIGNMENT_FLOAT64_IEEE 1",
        "    /end MOD_COMMON",
        *a2l_xcp.if_data(can_id_cmd, can_id_res, bitrate, period_s, seed_key_dll),
        *_compu_methods(objs),
    ]
    for t in sorted({o.a2l_type for o in objs.values() if o.calibration}):
        lines += [f"    /begin RECORD_LAYOUT RL_{t} FNC_VALUES 1 {t} ROW_DIR DIRECT",
                  "    /end RECORD_LAYOUT"]
    for o in objs.values():
        lines += _object(o)
    lines += ["  /end MODULE", "/end PROJECT", ""]
    write_text_atomic(Path(out), "\n".join(lines))
    return len(objs)
