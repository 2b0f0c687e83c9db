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
