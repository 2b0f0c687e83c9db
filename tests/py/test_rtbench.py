"""rtbench's machine baseline: cyclictest's histogram read into the printed line (a stand-in
cyclictest on PATH prints a known report), and a plain skip without it."""
from __future__ import annotations

import os

from host_sim.bench import rtbench

REPORT = """# /dev/cpu_dma_latency set to 0us
000000 000000
000001 000000
000020 000600
000030 000300
000050 000090
001500 000007
019999 000001
# Total: 000000998
# Min Latencies: 00020
# Avg Latencies: 00031
# Max Latencies: 25000
# Histogram Overflows: 00002
"""


def test_machine_line_reads_cyclictest(tmp_path, monkeypatch) -> None:
    fake = tmp_path / "cyclictest"
    args = tmp_path / "args"
    fake.write_text(f"#!/bin/sh\necho \"$@\" > {args}\ncat <<'X'\n{REPORT}X\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    line = rtbench.machine_line(1.0, 1)
    # 1000 wake-ups: 998 in the histogram plus 2 beyond it; p50 at 20 us, p99 at 50 us (the
    # 990th); the maximum is cyclictest's own; 7 + 1 + 2 more than 1 ms late
    assert line == ("machine: cyclictest 1 s at 1000 Hz on CPU 1, wake-up late p50/p99/max "
                    "20/50/25000 us, 10 of 1000 more than 1 ms late")
    assert args.read_text().split() == ["-m", "-p", "80", "-i", "1000", "-l", "1000", "-t",
                                        "1", "-q", "-h", "20000", "-a", "1"]


def test_machine_line_without_cyclictest(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    assert rtbench.machine_line(1.0, None) == \
        "machine: skipped: cyclictest not installed (apt-get install rt-tests)"


# What the machine took: /proc/stat's steal and the stall probe (host_sim/bench/machine_probe)

STAT = """cpu  2594003 2134 318184 1924053 7396 0 2834 113904 5000 0
cpu0 1143943 1165 142081 1132415 2090 0 544 55869 0 0
cpu1 1450059 969 176102 791637 5306 0 2289 58034 0 0
intr 1 2 3
"""


def test_proc_stat_lines_are_read_with_steal_in_the_total() -> None:
    """The total is user..steal (guest is inside user already), for all CPUs or one."""
    from host_sim.bench.machine_probe import CpuTimes, parse_proc_stat
    assert parse_proc_stat(STAT) == CpuTimes(
        total=2594003 + 2134 + 318184 + 1924053 + 7396 + 0 + 2834 + 113904, steal=113904)
    assert parse_proc_stat(STAT, "cpu1").steal == 58034
    import pytest
    with pytest.raises(ValueError, match="no cpu7 line"):
        parse_proc_stat(STAT, "cpu7")
    with pytest.raises(ValueError, match="4 fields"):
        parse_proc_stat("cpu 1 2 3 4\n")


def test_steal_is_the_stolen_share_of_the_window() -> None:
    from host_sim.bench.machine_probe import CpuTimes, steal_percent
    assert steal_percent(CpuTimes(1000, 10), CpuTimes(3000, 60)) == 2.5  # 50 of 2000 ticks
    assert steal_percent(CpuTimes(1000, 10), CpuTimes(1000, 10)) == 0.0  # an empty window


def test_stalls_are_the_gaps_beyond_the_sleep() -> None:
    """Wake-ups 1 ms apart but for a 50 ms gap, a 2.5 ms one and one 0.9 ms late (no stall):
    two stalls, 49 + 1.5 ms, the longest 49 ms; one stall is counted once, not in every
    later wake-up."""
    from host_sim.bench.machine_probe import summarise
    t = [0.0, 0.001, 0.002, 0.052, 0.053, 0.0555, 0.0574, 0.0584]
    s = summarise(t)
    assert (s.wakes, s.count) == (7, 2)
    assert abs(s.total_ms - 50.5) < 1e-9 and abs(s.longest_ms - 49.0) < 1e-9
    assert abs(s.seconds - 0.0584) < 1e-12
    assert summarise([5.0]).count == 0 and summarise([5.0]).seconds == 0.0


def test_the_realtime_line_ends_with_what_the_machine_took() -> None:
    from host_sim.bench.machine_probe import MachineReading, Stalls
    summary = {"steps": 60000, "controlled_periods": 58627, "stale_faults_in_run": 14,
               "plant_missed_deadlines": 157, "plant_cpu_percent": 21.3,
               "firmware": {"late_p50_us": 0, "late_p99_us": 404, "late_max_us": 20854}}
    m = MachineReading(Stalls(wakes=61000, seconds=62.0, count=40, total_ms=812.4,
                              longest_ms=37.0), steal_pct=2.04, steal_fw_cpu_pct=3.1,
                       placement="on CPU 0, SCHED_FIFO 1")
    line = rtbench.realtime_line("canshim", summary, 60.0, 1000.0, m)
    assert line == ("realtime[canshim]: 60 s at 1000 Hz, controlled 58627 of 60000, stale "
                    "faults 14, plant misses 157, firmware late p50/p99/max 0/404/20854 us, "
                    "plant cpu 21.3 %, lost 1373 periods, machine stalled 812 ms (steal 2.0 %)")
    from host_sim.bench.machine_probe import machine_detail
    assert machine_detail(m) == (
        "  machine in the run's 62.0 s: probe on CPU 0, SCHED_FIFO 1, 61000 wake-ups of 1 ms, "
        "40 late by more than 1 ms, 812 ms in all, longest 37.0 ms; steal 2.0 % of all CPU "
        "time, on the firmware's CPU 3.1 %")


def test_the_probe_runs_off_the_firmwares_cpu() -> None:
    from host_sim.bench.machine_probe import probe_cpu
    cpus = sorted(os.sched_getaffinity(0))
    assert probe_cpu(None) is None
    if len(cpus) > 1:
        assert probe_cpu(cpus[-1]) in cpus[:-1]
    else:
        assert probe_cpu(cpus[0]) is None


PROBED = """
import sys, time
from host_sim.bench.machine_probe import StallProbe
with StallProbe(None) as p:
    time.sleep(0.05)
    print("probing", flush=True)
    sys.stdin.readline()  # the test stops and continues this process, then says go on
    time.sleep(0.05)
r = p.reading
print(r.stalls.count, r.stalls.longest_ms, r.stalls.wakes, r.steal_pct is not None)
"""


def test_the_probe_sees_a_process_stopped_for_50_ms() -> None:
    """The probe in a child process that is SIGSTOPped for at least 50 ms (the test sleeps
    that long between SIGSTOP and SIGCONT): a stall of at least 49 ms (the gap spans the
    stop, less the 1 ms sleep), found in its own wake-ups."""
    import signal
    import subprocess
    import sys
    import time

    from conftest import REPO
    child = subprocess.Popen([sys.executable, "-c", PROBED], cwd=REPO, text=True,
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    assert child.stdin is not None and child.stdout is not None
    try:
        assert child.stdout.readline().strip() == "probing"
        os.kill(child.pid, signal.SIGSTOP)
        time.sleep(0.05)
        os.kill(child.pid, signal.SIGCONT)
        child.stdin.write("go\n")
        child.stdin.flush()
        count, longest, wakes, has_steal = child.stdout.readline().split()
    finally:
        child.kill()
        child.wait()
    assert int(count) >= 1 and float(longest) >= 49.0 and int(wakes) > 10
    assert has_steal == "True"  # /proc/stat was read before and after
