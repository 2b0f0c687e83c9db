"""The full MCU image boots in qemu (netduinoplus2, an STM32F405) to its main loop.

qemu models the core, the SysTick, the timers and the USARTs but not the RCC or the bxCAN:
the clock tree must fall back to the HSI, the CAN driver's bounded waits must report the
missing peripheral, and the firmware must run its control tick in the safe state (u_safe,
nothing sent) instead of hanging. The console (USART1) is read from qemu's serial port.
"""
from __future__ import annotations

import json
import re
import selectors
import subprocess
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ELF = REPO / "build" / "target" / "rbfctl.elf"
QEMU = ["qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none",
        "-serial", "stdio", "-icount", "shift=0,sleep=off"]
STATUS = re.compile(r"^status: t=(\d+) s ticks=(\d+) controlled=(\d+) state=(\w+) u=(\S+)"
                    r"(?: \(u_safe\))? can=(\w+) rx=(\d+) tx=(\d+) tx_dropped=(\d+)")


def console(elf: Path, until: re.Pattern[str], count: int, timeout_s: float) -> list[str]:
    """Boot elf and return its console lines once `count` lines match `until` (or the time
    runs out); qemu is stopped either way."""
    if not elf.exists():
        pytest.fail(f"{elf} missing: run make target")
    proc = subprocess.Popen(QEMU + ["-kernel", str(elf)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    assert proc.stdout is not None
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    buf = b""
    end = time.monotonic() + timeout_s
    try:
        while time.monotonic() < end:
            if not sel.select(timeout=0.2):
                if proc.poll() is not None:
                    break
                continue
            chunk = proc.stdout.read1(4096)
            if not chunk:
                break
            buf += chunk
            if sum(1 for ln in _complete_lines(buf) if until.search(ln)) >= count:
                break
    finally:
        proc.kill()
        proc.wait()
    return _complete_lines(buf)


def _complete_lines(buf: bytes) -> list[str]:
    """The lines that have their newline (qemu is stopped in the middle of one)."""
    text = buf.decode(errors="replace").replace("\r", "")
    return [ln for ln in text.split("\n")[:-1] if ln]


def _epk(elf: Path) -> str:
    """The build identity compiled into elf (its symbol rbfctl_epk)."""
    from elftools.elf.elffile import ELFFile
    with open(elf, "rb") as fh:
        f = ELFFile(fh)
        sym = f.get_section_by_name(".symtab").get_symbol_by_name("rbfctl_epk")[0]
        addr, size = sym["st_value"], sym["st_size"]
        for sec in f.iter_sections():
            inside = sec["sh_addr"] <= addr < sec["sh_addr"] + sec["sh_size"]
            if inside and sec["sh_type"] != "SHT_NOBITS":
                off = addr - sec["sh_addr"]
                return sec.data()[off:off + size].rstrip(b"\0").decode()
    raise AssertionError("no rbfctl_epk in the image")


def test_boots_to_safe_state_without_bxcan() -> None:
    lines = console(ELF, STATUS, 3, 120.0)
    text = "\n".join(lines)
    assert "rbfctl firmware, STM32F405/407" in text
    # qemu has no RCC model: the HSE never becomes ready, the bounded wait says so.
    assert "the HSE did not become ready" in text and "running on the 16 MHz HSI" in text
    assert "config: paper.toml case adapt_sw, order 2, period 1000 us" in text
    # qemu's STM32F405 has no RNG: the seeds' bytes come from the documented fallback, and
    # the banner says so; the EPK is the image's own (the string the A2L's MOD_PAR holds).
    assert "xcp: seeds from fallback: no RNG (.noinit counter)" in text
    assert f"xcp: EPK {_epk(ELF)}" in text
    assert ("can: bxCAN: the initialization request was not acknowledged (CAN_MSR.INAK) "
            "within 10 ms") in text
    assert "safe state: u = u_safe" in text
    assert "previous run ended in fault" not in text
    status = [STATUS.match(ln) for ln in lines if STATUS.match(ln)]
    assert len(status) >= 3, text
    ticks = [int(m.group(2)) for m in status]
    assert ticks == sorted(ticks) and ticks[0] >= 1000 and ticks[-1] > ticks[0], ticks
    for m in status:
        assert m.group(3) == "0"            # never controlled: no sample can arrive
        assert m.group(4) == "waiting"
        assert float(m.group(5)) == 0.0     # u_safe of the configuration
        assert m.group(6) == "down"
        assert m.group(8) == "0"            # nothing reached a mailbox
    dropped = [int(m.group(9)) for m in status]
    assert dropped[-1] > dropped[0] > 0     # the application kept trying; the driver counted
    # The driver is retried after every status line and fails the same bounded way.
    retries = [ln for ln in lines if ln.startswith("can: bxCAN: the initialization request")]
    assert len(retries) >= len(status)


def test_rejected_configuration_halts_in_safe_state(tmp_path: Path) -> None:
    p = json.loads((REPO / "host_sim" / "scenarios" / "paper_params.json").read_text())
    p["s_lim"] = 0.5 * p["phi"]  # S_LIM inside the boundary layer: the controller refuses it
    bad = tmp_path / "bad_params.json"
    bad.write_text(json.dumps(p))
    tgt = tmp_path / "target"
    # make target refuses such a file; the image's own check at boot is what is tested here
    subprocess.run(["make", "-s", "-C", str(REPO), f"TGT={tgt}", f"TARGET_PARAMS={bad}",
                    "TARGET_PARAMS_UNCHECKED=1", f"{tgt}/rbfctl.elf"], check=True,
                   capture_output=True, text=True)
    lines = console(tgt / "rbfctl.elf", re.compile(r"^halted in the safe state"), 1, 60.0)
    text = "\n".join(lines)
    assert "config: rejected by the controller: s_lim must be > phi" in text, text
    assert "halted in the safe state: nothing is sent" in text
    # Nothing after the halt: no tick, no CAN.
    assert not any(ln.startswith(("status:", "can:")) for ln in lines), text
