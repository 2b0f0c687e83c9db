"""Size, stack and double-precision report of the MCU image; fails when a budget is broken.

usage: python tools/target/report.py --elf IMAGE.elf --su-dir OBJDIR [--json OUT]
                                     [--indirect CALLER=CALLEE ...] [budgets]

- Flash = vectors + code + constants + the .data load image; static RAM = .data + .bss +
  .noinit (the stack is reserved separately by the linker script).
- Stack: the call graph comes from the image's disassembly (what was really linked, after
  inlining and garbage collection); each function's frame from gcc's -fstack-usage (.su files),
  or, for library code built without it, from every push, vpush and sub sp it holds. Indirect
  calls must be resolved with --indirect, or the report fails. An interrupt adds the
  exception frame with the FPU context (26 words).
- Double precision: no function reachable from the control tick may call a soft-float
  double helper (__aeabi_d*, __*df*); the image-wide list is printed too.
"""
from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

EXC_FRAME_FP = 26 * 4  # r0-r3, r12, lr, pc, xPSR + s0-s15, FPSCR, reserved
# libgcc's soft-float double routines: the ARM EABI names (__aeabi_dadd, __aeabi_f2d,
# __aeabi_cdcmple, ...) and the generic ones (__adddf3, __truncdfsf2, __floatsidf, ...).
DOUBLE_HELPER = re.compile(r"^(__aeabi_(d[a-z0-9]+|[a-z0-9]*2d[a-z]*|c?d[a-z]*cmp\w*)"
                           r"|__[a-z]*df[a-z0-9]*)$")
FLASH_SECTIONS = (".isr_vector", ".text", ".rodata", ".ARM.exidx", ".data")
RAM_SECTIONS = (".data", ".bss", ".noinit")

_FUNC = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
_INSN = re.compile(r"^\s*([0-9a-f]+):\s+(?:[0-9a-f]{4}(?: [0-9a-f]{4})?\s+)?(\S+)\s*(.*)$")
_TARGET = re.compile(r"^[0-9a-f]+ <([^>+]+)>$")
_REGLIST = re.compile(r"\{([^}]*)\}")


@dataclass
class Function:
    """One function of the image as the disassembly shows it."""

    name: str
    calls: set[str] = field(default_factory=set)
    indirect: bool = False
    frame_bytes: int = 0


def _reglist_words(text: str) -> int:
    """Registers in a {r4, r5-r7, d8-d9} list, in 32-bit words."""
    m = _REGLIST.search(text)
    if not m:
        return 0
    words = 0
    for part in (p.strip() for p in m.group(1).split(",")):
        scale = 2 if part.startswith("d") else 1
        if "-" in part:
            first, last = part.split("-")
            words += scale * (int(last[1:]) - int(first[1:]) + 1)
        elif part:
            words += scale
    return words


_COND_BRANCH = re.compile(r"^b(eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?(\.[nw])?$")


def parse_disassembly(text: str) -> dict[str, Function]:
    """Functions, their direct calls (bl, and branches to another function's start: tail
    calls), whether they make indirect calls (blx rN, bx rN other than lr), and the stack
    they reserve: every push, vpush and sub sp in the body counts, so a shrink-wrapped
    prologue is not missed (an upper bound for library code that has no .su)."""
    funcs: dict[str, Function] = {}
    cur: Function | None = None
    for line in text.splitlines():
        m = _FUNC.match(line)
        if m:
            cur = funcs.setdefault(m.group(2), Function(m.group(2)))
            continue
        m = _INSN.match(line)
        if cur is None or not m:
            continue
        op, args = m.group(2), m.group(3).split("@")[0].strip()
        target = _TARGET.match(args)
        if op in ("push", "push.w", "vpush") or (op == "stmdb" and args.startswith("sp!")):
            cur.frame_bytes += 4 * _reglist_words(args)
        elif op in ("sub", "sub.w", "subw") and args.startswith("sp,") and "#" in args:
            cur.frame_bytes += int(args.split("#")[1].split()[0], 0)
        elif op in ("bl", "blx") and target:
            cur.calls.add(target.group(1))
        elif op == "blx" or (op == "bx" and args != "lr"):
            cur.indirect = True
        elif _COND_BRANCH.match(op) and target and target.group(1) != cur.name:
            cur.calls.add(target.group(1))
    return funcs


def parse_su(text: str) -> dict[str, tuple[int, str]]:
    """gcc -fstack-usage lines 'file:line:col:name<TAB>bytes<TAB>qualifier' -> name: (bytes,
    qualifier). A name defined in several files keeps its largest frame."""
    out: dict[str, tuple[int, str]] = {}
    for line in text.splitlines():
        parts = line.split("\t")
        if len(parts) != 3:
            continue
        name = parts[0].rsplit(":", 1)[-1]
        size, qual = int(parts[1]), parts[2].strip()
        if name not in out or size > out[name][0]:
            out[name] = (size, qual)
    return out


@dataclass
class StackResult:
    """The deepest call chain from a root."""

    root: str
    bytes: int
    path: list[tuple[str, int, str]]  # (function, frame bytes, source of the number)
    problems: list[str]


def worst_stack(root: str, funcs: dict[str, Function], su: dict[str, tuple[int, str]],
                indirect: dict[str, list[str]]) -> StackResult:
    """Depth-first search for the deepest chain; recursion and unresolved indirect calls are
    problems (the depth would have no bound)."""
    problems: list[str] = []
    memo: dict[str, tuple[int, list[tuple[str, int, str]]]] = {}

    def frame(name: str) -> tuple[int, str]:
        if name in su:
            size, qual = su[name]
            if qual != "static":
                problems.append(f"{name}: stack usage is {qual} (-fstack-usage)")
            return size, "su"
        f = funcs.get(name)
        return (f.frame_bytes if f else 0), "disassembly"

    def visit(name: str, stack: tuple[str, ...]) -> tuple[int, list[tuple[str, int, str]]]:
        if name in stack:
            problems.append("recursion: " + " > ".join(stack + (name,)))
            return 0, []
        if name in memo:
            return memo[name]
        f = funcs.get(name)
        size, src = frame(name)
        callees = set(f.calls) if f else set()
        if f is not None and f.indirect:
            if name in indirect:
                callees |= set(indirect[name])
            else:
                problems.append(f"{name}: indirect call not resolved "
                                f"(add --indirect {name}=CALLEE)")
        best: tuple[int, list[tuple[str, int, str]]] = (0, [])
        for c in sorted(callees):
            sub = visit(c, stack + (name,))
            if sub[0] > best[0]:
                best = sub
        memo[name] = (size + best[0], [(name, size, src)] + best[1])
        return memo[name]

    if root not in funcs:
        return StackResult(root, 0, [], [f"{root}: not in the image"])
    total, path = visit(root, ())
    return StackResult(root, total, path, sorted(set(problems)))


def reachable(root: str, funcs: dict[str, Function], indirect: dict[str, list[str]]) -> set[str]:
    """Every function a call chain from root can reach."""
    seen: set[str] = set()
    todo = [root]
    while todo:
        n = todo.pop()
        if n in seen:
            continue
        seen.add(n)
        f = funcs.get(n)
        if f:
            todo.extend(f.calls)
            todo.extend(indirect.get(n, []))
    return seen


def double_callers(names: set[str], funcs: dict[str, Function]) -> list[tuple[str, str]]:
    """(caller, helper) for every call to a soft-float double helper from names."""
    out = []
    for n in sorted(names):
        f = funcs.get(n)
        for c in sorted(f.calls if f else ()):
            if DOUBLE_HELPER.match(c):
                out.append((n, c))
    return out


def section_sizes(elf: Path, size_tool: str) -> dict[str, int]:
    """Section name -> bytes (arm-none-eabi-size -A)."""
    text = subprocess.run([size_tool, "-A", str(elf)], capture_output=True, text=True,
                          check=True).stdout
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0].startswith(".") and parts[1].isdigit():
            out[parts[0]] = int(parts[1])
    return out


def _fmt_path(r: StackResult) -> str:
    return " > ".join(f"{n} {b}{'*' if s == 'disassembly' else ''}" for n, b, s in r.path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", type=Path, required=True, help="the linked image")
    ap.add_argument("--su-dir", type=Path, required=True, help="folder of the .su files")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON")
    ap.add_argument("--tick", default="SysTick_Handler", help="the control tick's interrupt")
    ap.add_argument("--can-isr", action="append", default=None,
                    help="interrupts that may preempt the tick (default: CAN1_RX0_IRQHandler, "
                         "CAN1_SCE_IRQHandler)")
    ap.add_argument("--indirect", action="append", default=[], metavar="CALLER=CALLEE",
                    help="resolve an indirect call (repeatable)")
    # The STM32F405/407's whole flash (1 MiB, hal/stm32f4/stm32f405.ld): the project's own
    # 32 KiB limit was raised to it for the XCP tool support (issue 20), which needs more.
    ap.add_argument("--flash-max", type=int, default=1024 * 1024,
                    help="bytes (default 1 MiB, the STM32F405's flash)")
    ap.add_argument("--ram-max", type=int, default=8 * 1024, help="bytes (default 8 KiB)")
    ap.add_argument("--stack-max", type=int, default=1024,
                    help="control path stack, bytes (default 1 KiB)")
    ap.add_argument("--stack-reserve", type=int, default=4096,
                    help="the stack the linker script keeps (stm32f405.ld _min_stack)")
    ap.add_argument("--tool-prefix", default="arm-none-eabi-")
    a = ap.parse_args(argv)
    can_isrs = a.can_isr or ["CAN1_RX0_IRQHandler", "CAN1_SCE_IRQHandler"]
    indirect: dict[str, list[str]] = {}
    for spec in a.indirect:
        caller, _, callee = spec.partition("=")
        if not callee:
            ap.error(f"--indirect {spec}: expected CALLER=CALLEE")
        indirect.setdefault(caller, []).append(callee)
    if not a.elf.exists():
        print(f"report: {a.elf} does not exist: run make target", file=sys.stderr)
        return 2
    su_files = sorted(a.su_dir.glob("*.su"))
    if not su_files:
        print(f"report: no .su files in {a.su_dir}: compile with -fstack-usage", file=sys.stderr)
        return 2

    sizes = section_sizes(a.elf, a.tool_prefix + "size")
    flash = sum(sizes.get(s, 0) for s in FLASH_SECTIONS)
    ram = sum(sizes.get(s, 0) for s in RAM_SECTIONS)
    dis = subprocess.run([a.tool_prefix + "objdump", "-d", str(a.elf)], capture_output=True,
                         text=True, check=True).stdout
    funcs = parse_disassembly(dis)
    su = parse_su("\n".join(f.read_text() for f in su_files))

    tick = worst_stack(a.tick, funcs, su, indirect)
    isrs = [worst_stack(r, funcs, su, indirect) for r in can_isrs]
    main_r = worst_stack("main", funcs, su, indirect)
    tick_total = tick.bytes + EXC_FRAME_FP
    isr_worst = max(isrs, key=lambda r: r.bytes)
    system = main_r.bytes + tick_total + isr_worst.bytes + EXC_FRAME_FP
    ctl_funcs = reachable(a.tick, funcs, indirect)
    doubles = double_callers(ctl_funcs, funcs)
    doubles_all = double_callers(set(funcs), funcs)

    failures: list[str] = []
    for r in [tick, main_r] + isrs:
        failures += r.problems
    if flash > a.flash_max:
        failures.append(f"flash {flash} B is over the budget of {a.flash_max} B")
    if ram > a.ram_max:
        failures.append(f"static RAM {ram} B is over the budget of {a.ram_max} B")
    if tick_total > a.stack_max:
        failures.append(f"control path stack {tick_total} B is over the budget of {a.stack_max} B")
    if system > a.stack_reserve:
        failures.append(f"worst-case nesting {system} B is over the {a.stack_reserve} B reserve")
    for caller, helper in doubles:
        failures.append(f"double precision in the control path: {caller} calls {helper}")

    def pct(x: int, of: int) -> str:
        return f"{100.0 * x / of:.0f} %"

    print(f"image {a.elf}")
    print(f"  flash      {flash:6d} B of {a.flash_max} ({pct(flash, a.flash_max)})  "
          + ", ".join(f"{s} {sizes[s]}" for s in FLASH_SECTIONS if s in sizes))
    print(f"  static RAM {ram:6d} B of {a.ram_max} ({pct(ram, a.ram_max)})  "
          + ", ".join(f"{s} {sizes[s]}" for s in RAM_SECTIONS if s in sizes)
          + f"; stack reserve {a.stack_reserve} B")
    print("stack (frames from -fstack-usage; * = from the disassembly (push, vpush, sub sp))")
    print(f"  control tick {tick_total:5d} B of {a.stack_max} ({pct(tick_total, a.stack_max)}): "
          f"{tick.bytes} B of calls + {EXC_FRAME_FP} B exception frame")
    print(f"    {_fmt_path(tick)}")
    for r in isrs:
        print(f"  {r.root} {r.bytes + EXC_FRAME_FP} B: {_fmt_path(r)}")
    print(f"  main {main_r.bytes} B: {_fmt_path(main_r)}")
    print(f"  worst case, main + tick + CAN interrupt nested: {system} B of the "
          f"{a.stack_reserve} B reserve")
    print(f"double precision: {len(ctl_funcs)} functions reachable from {a.tick}, "
          f"{len(doubles)} calls to soft-float double helpers"
          + (f"; image-wide: {', '.join(f'{c}->{h}' for c, h in doubles_all)}" if doubles_all
             else "; none in the whole image"))
    xcp = xcp_cost(a.elf, a.elf.with_suffix(".map"))
    if xcp is not None:
        print(f"xcp: flash {xcp['flash_bytes']} B ({', '.join(XCP_OBJECTS)}), RAM "
              f"{xcp['ram_bytes']} B (app_t's xcp, cal and cal_ref, {xcp['tx_frames']} more "
              "frames of the transmit queue)")
    seeds = seed_source(a.tool_prefix, a.elf)
    print(f"xcp seeds: {seeds}")
    if a.json:
        a.json.write_text(json.dumps({
            "xcp": xcp, "xcp_seeds": seeds,
            "flash_bytes": flash, "ram_bytes": ram, "sections": sizes,
            "tick_stack_bytes": tick_total, "tick_path": tick.path,
            "main_stack_bytes": main_r.bytes,
            "isr_stack_bytes": {r.root: r.bytes + EXC_FRAME_FP for r in isrs},
            "system_stack_bytes": system, "control_functions": sorted(ctl_funcs),
            "double_calls_control": doubles, "double_calls_image": doubles_all,
            "failures": failures}, indent=1) + "\n")
    for f in failures:
        print(f"report: FAIL: {f}", file=sys.stderr)
    return 1 if failures else 0


def seed_source(prefix: str, elf: Path) -> str:
    """Where the image's XCP seeds come from, by the functions it links (hal_random.c): the
    RNG peripheral, with the .noinit fallback the boot banner names when the RNG gives
    nothing; or neither."""
    nm = subprocess.run([prefix + "nm", str(elf)], capture_output=True, text=True, check=True)
    names = {ln.split()[-1].split(".")[0] for ln in nm.stdout.splitlines() if ln.strip()}
    if {"hal_random", "rng_word"} <= names:  # rng_word may be a .constprop clone
        return ("the RNG peripheral (RNG at 0x50060800, hal_random.c), and its .noinit fallback "
                "when the RNG gives nothing good (the boot banner says which ran)")
    if "hal_random" in names:
        return "hal_random without the RNG peripheral: the fallback only"
    return "no random source linked"


XCP_OBJECTS = ("xcp.o", "xcp_daq.o", "xcp_budget.o", "xcp_memory.o", "siphash.o", "app_xcp.o",
               "tuning.o")
_MAP_LINE = re.compile(r"^\s*(?:\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+\.o)\s*$")


def xcp_cost(elf: Path, map_file: Path) -> dict | None:
    """What XCP costs: the flash of its objects' kept sections (the link map), and the RAM of
    its part of app_t (the DWARF) with the transmit queue's room for DAQ packets."""
    if not map_file.exists():
        return None
    flash = 0
    text = map_file.read_text()
    body = text[text.find("Linker script and memory map"):]
    for line in body.splitlines():
        m = _MAP_LINE.match(line)
        if m and Path(m.group(3)).name in XCP_OBJECTS and int(m.group(1), 16) >= 0x08000000:
            flash += int(m.group(2), 16)
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from host_sim.xcp.a2l import _find_struct
    app = _find_struct(elf, "app_t")
    ram = sum(app.members[k][1].size for k in ("xcp", "cal", "cal_ref"))
    tx = app.members["tx"][1]
    assert tx.element is not None
    frames = tx.count - 9  # app.h APP_MAX_TX: 9 frames a tick without XCP, then DAQ + reply
    return {"flash_bytes": flash, "ram_bytes": ram + frames * tx.element.size,
            "tx_frames": frames}


if __name__ == "__main__":
    sys.exit(main())
