"""The real-time benchmark: the firmware's 1 kHz loop against the Python plant for 60 s, and
lockstep round trips, printed per transport (`make bench`, `python -m host_sim rtbench`).

Transports:
- canshim: on a kernel without SocketCAN, tools/canshim maps both processes' CAN_RAW
  sockets onto AF_UNIX datagrams through a hub, on a private bus of tools/with-bus (no root
  needed), or on the bus of the with-bus rtbench runs in. A socket-level stand-in, not CAN:
  every line it prints says canshim.
- vcan: where this kernel has vcan (vcan0 up), the same runs on it.
Under software emulation (tools/vm) the timing would measure the emulator, so it is not run
there.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from host_sim.bench.machine_probe import (
    MachineReading,
    StallProbe,
    machine_detail,
    machine_suffix,
)
from host_sim.support.paths import BUILD, REPO

SHIM = BUILD / "canshim.so"
HUB = BUILD / "canshim_hub"


def realtime_line(transport: str, s: dict, seconds: float, rate_hz: float,
                  machine: MachineReading | None = None) -> str:
    """The issue's form of the real-time line, from a `hil` JSON summary. Stale faults are
    those the plant saw during the run (FW_ACTUATOR's stale bit): the firmware's own count
    also has the one when the plant stops first, at the end. With what the machine took in
    the run's seconds, it ends `, lost L periods, machine stalled M ms (steal S %)`: L the
    periods not controlled, M the probe's total stalled time (machine_probe)."""
    fw = s["firmware"]
    tail = "" if machine is None else machine_suffix(
        int(s["steps"]) - int(s["controlled_periods"] or 0), machine)
    return (f"realtime[{transport}]: {seconds:g} s at {rate_hz:g} Hz, controlled "
            f"{s['controlled_periods']} of {s['steps']}, stale faults {s['stale_faults_in_run']}, "
            f"plant misses {s['plant_missed_deadlines']}, firmware late p50/p99/max "
            f"{fw.get('late_p50_us')}/{fw.get('late_p99_us')}/{fw.get('late_max_us')} us, "
            f"plant cpu {s['plant_cpu_percent']:.1f} %{tail}")


def lockstep_line(transport: str, s: dict) -> str:
    """The issue's form of the lockstep line."""
    return f"lockstep[{transport}]: {s['round_trips_per_s']:.0f} round trips/s"


def default_cpu() -> int | None:
    """The CPU the benchmark pins the plant and the firmware to: the last one this process
    may use, when it may use two or more (the others stay for the hub and the rest)."""
    cpus = sorted(os.sched_getaffinity(0))
    return cpus[-1] if len(cpus) > 1 else None


def _placement(cpu: int | None, spin_us: int) -> list[str]:
    """host_sim hil's options for the pinning and the firmware's busy-wait (which hil passes
    on in real time only)."""
    return (["--cpu", str(cpu)] if cpu is not None else []) + \
        (["--spin-us", str(spin_us)] if spin_us else [])


def _hil(out: Path, mode: str, steps: int, env: dict[str, str],
         placement: list[str] | None = None) -> dict:
    cmd = [sys.executable, "-m", "host_sim", "hil", "--mode", mode, "--steps", str(steps),
           "--out", str(out), "-q", "--no-bus-log", *(placement or [])]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=steps * 0.01 + 120)
    summary = out / f"adapt_sw_{mode}.json"
    if proc.returncode in (5, 6) and summary.exists():  # the run's figures stand: say why
        print(f"  ({mode}: hil exited {proc.returncode}: " + "; ".join(
            ln.strip() for ln in proc.stdout.splitlines()
            if "LEFT ITS REGION" in ln or "TWO PRODUCERS" in ln) + ")", flush=True)
    elif proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return json.loads(summary.read_text())


def inside(transport: str, seconds: float, lockstep_steps: int,
           xcp_seconds: float = 10.0, cpu: int | None = None, spin_us: int = 0) -> int:
    """Run both benchmarks on a transport that is ready (the shim's hub is up, or vcan0),
    with the plant and the firmware on CPU cpu (None: anywhere) and the firmware's
    busy-wait of spin_us before each real-time tick."""
    env = dict(os.environ)
    if transport == "canshim":
        env["LD_PRELOAD"] = str(SHIM)
        env["RBFCTL_TRANSPORT"] = "canshim"
    with tempfile.TemporaryDirectory() as tmp:
        with StallProbe(cpu) as probe:  # in the run's seconds, off the firmware's CPU
            s = _hil(Path(tmp) / "rt", "realtime", int(round(seconds * 1000)), env,
                     _placement(cpu, spin_us))
        assert probe.reading is not None
        print(realtime_line(transport, s, seconds, 1000.0, probe.reading), flush=True)
        print(machine_detail(probe.reading) + f"; the run's loop {s['wall_s']:.1f} s",
              flush=True)
        print("  real-time settings: " + "; ".join(
            f"{k}: {v}" for k, v in s["plant_rt_settings"].items()), flush=True)
        s = _hil(Path(tmp) / "ls", "lockstep", lockstep_steps, env,
                 _placement(cpu, spin_us))
        print(lockstep_line(transport, s), flush=True)
        if xcp_seconds > 0:
            d = _xcp_daq(Path(tmp) / "xcp", xcp_seconds, env, _placement(cpu, spin_us))
            if d is None:
                return 1
            print(xcp_line(d), flush=True)
            print(f"  {transport}: {d['records']} records of {', '.join(d['signals'])} in "
                  f"{d['seconds']:g} s during a real-time HIL run; the bus load is the "
                  "firmware's worst case at 1 Mbit/s (vcan and the shim have no bit timing)",
                  flush=True)
    return 0


def xcp_line(d: dict) -> str:
    """The issue's form of the XCP line, from `host_sim xcp daq --json`."""
    rate = 1e6 / d["period_us"] / d["prescaler"]
    return (f"xcp: DAQ {len(d['signals'])} signals at {rate:g} Hz, ODT lost {d['odts_lost']}, "
            f"bus load {d['bus_load_pct']:.1f} %")


# The most a 1 kHz DAQ list can carry next to the paper plant's control traffic (77 % of
# 1 Mbit/s, worst case): two ODTs of one 4-byte signal each, 98 % in all.
XCP_SIGNALS = ("S", "ticks")


def _xcp_daq(out: Path, seconds: float, env: dict[str, str],
             placement: list[str] | None = None) -> dict | None:
    """A DAQ list on the running firmware (a real-time HIL run around it); None, said in a
    printed line, when the DAQ failed."""
    out.mkdir(parents=True, exist_ok=True)
    secret = out / "secret.hex"
    secret.write_text(os.urandom(16).hex() + "\n")
    steps = int(round((seconds + 4.0) * 1000))
    hil = subprocess.Popen([sys.executable, "-m", "host_sim", "hil", "--mode", "realtime",
                            "--steps", str(steps), "--out", str(out), "-q", "--no-bus-log",
                            "--xcp-secret-file", str(secret), "--xcp-max-load", "100",
                            *(placement or [])],
                           cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    try:
        time.sleep(2.0)  # the firmware and the plant's start-up handshake
        ping = subprocess.run([sys.executable, "-m", "host_sim", "xcp", "ping", "--count",
                               "1000"], cwd=REPO, env=env, capture_output=True, text=True,
                              timeout=120)
        print((ping.stdout.strip() or f"xcp: ping failed ({ping.returncode}): "
               f"{ping.stderr.strip()[-300:]}") + " during a real-time HIL run at 1 kHz",
              flush=True)
        result = out / "daq.json"
        proc = subprocess.run([sys.executable, "-m", "host_sim", "xcp", "--secret-file",
                               str(secret), "daq", *XCP_SIGNALS, "--seconds", f"{seconds:g}",
                               "--json", str(result)], cwd=REPO, env=env, capture_output=True,
                              text=True, timeout=seconds + 60)
        if proc.returncode != 0 or not result.exists():
            last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
            print(f"xcp: DAQ failed (host_sim xcp daq exited {proc.returncode}: {last[-300:]})",
                  flush=True)
            return None
        return json.loads(result.read_text())
    finally:
        _err = hil.communicate(timeout=seconds + 120)[1]
        if hil.returncode != 0:
            print(f"  (the HIL run around the DAQ ended with {hil.returncode}: "
                  f"{_err.strip()[-300:]})", flush=True)


def run_canshim(seconds: float, lockstep_steps: int, cpu: int | None = None,
                spin_us: int = 0) -> int:
    """The shim's run on a bus of its own: inside a tools/with-bus already (its bus is
    ready), at once; otherwise under tools/with-bus (a private bus, no root needed)."""
    if not (SHIM.exists() and HUB.exists()):
        print(f"realtime[canshim]: skipped: {SHIM.name} or {HUB.name} not built (make all)")
        return 0
    if os.environ.get("RBFCTL_TRANSPORT") == "canshim" and os.environ.get("CANSHIM_BUS"):
        return inside("canshim", seconds, lockstep_steps, cpu=cpu, spin_us=spin_us)
    cmd = [str(REPO / "tools" / "with-bus"), "--", sys.executable, "-m", "host_sim",
           "rtbench", "--transport", "canshim", "--inside", "--seconds", f"{seconds:g}",
           "--lockstep-steps", str(lockstep_steps), "--cpu",
           "none" if cpu is None else str(cpu), "--spin-us", str(spin_us)]
    return subprocess.run(cmd, cwd=REPO).returncode


def machine_line(seconds: float, cpu: int | None) -> str:
    """The machine's own wake-up latency at 1 kHz, what any loop here starts from: cyclictest
    (rt-tests), one SCHED_FIFO thread on the benchmark's CPU, nothing else of ours running.
    Percentiles from its 1 us histogram (to 20 ms), the maximum from its own report."""
    if shutil.which("cyclictest") is None:
        return "machine: skipped: cyclictest not installed (apt-get install rt-tests)"
    loops = max(1, int(round(seconds * 1000)))
    cmd = ["cyclictest", "-m", "-p", "80", "-i", "1000", "-l", str(loops), "-t", "1", "-q",
           "-h", "20000"] + (["-a", str(cpu)] if cpu is not None else [])
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 60)
    hist = [(int(a[0]), int(a[1])) for a in (ln.split() for ln in proc.stdout.splitlines())
            if len(a) == 2 and a[0].isdigit()]
    total = sum(c for _, c in hist)
    if proc.returncode != 0 or total == 0:
        return f"machine: cyclictest failed ({proc.returncode}): {proc.stderr.strip()[-200:]}"

    def pct(q: float) -> int:
        acc = 0
        for us, c in hist:
            acc += c
            if acc >= q * total:
                return us
        return hist[-1][0]
    tags = {ln.split(":")[0]: ln.split(":")[1].split() for ln in proc.stdout.splitlines()
            if ln.startswith("# ") and ":" in ln}
    overflows = int((tags.get("# Histogram Overflows") or ["0"])[0])
    late = int((tags.get("# Max Latencies") or ["0"])[0])
    total += overflows  # beyond the 20 ms histogram: late by more than 1 ms too
    over = sum(c for us, c in hist if us > 1000) + overflows
    return (f"machine: cyclictest {seconds:g} s at 1000 Hz{'' if cpu is None else f' on CPU {cpu}'}"
            f", wake-up late p50/p99/max {pct(0.5)}/{pct(0.99)}/{late} us, {over} of {total} "
            "more than 1 ms late")


def has_vcan() -> bool:
    """Whether vcan0 exists on this kernel."""
    return Path("/sys/class/net/vcan0").exists()


def main(transports: list[str], seconds: float, lockstep_steps: int,
         inside_ns: bool = False, cpu: int | None = None, spin_us: int = 0) -> int:
    """Each transport's lines (or why it was skipped)."""
    rc = 0
    start = time.perf_counter()
    if not inside_ns:
        print(machine_line(min(seconds, 20.0), cpu), flush=True)
    for t in transports:
        if t == "canshim":
            rc |= inside(t, seconds, lockstep_steps, cpu=cpu, spin_us=spin_us) \
                if inside_ns else run_canshim(seconds, lockstep_steps, cpu, spin_us)
        elif t == "vcan":
            if has_vcan():
                rc |= inside(t, seconds, lockstep_steps, cpu=cpu, spin_us=spin_us)
            else:
                print("realtime[vcan]: skipped: this kernel has no vcan0 (in the emulated "
                      "kernel the figures would measure the emulator)")
    if not inside_ns:
        print(f"rtbench: {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return rc
