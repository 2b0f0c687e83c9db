"""Two producers on one bus, over the CAN-socket stand-in (tools/canshim): a second
`host_sim hil` on a bus where one runs is refused before it starts anything, naming the
protocol's ids it heard, and the first run is unharmed; a second producer of plant samples
forced onto a running firmware makes the firmware name its two-sources fault (its summary's
source_faults) and `host_sim hil` say TWO PRODUCERS and exit 6."""
from __future__ import annotations

import json
import subprocess
import textwrap
from pathlib import Path

import pytest

from conftest import HUB, REPO, SHIM, can_unshare

pytestmark = pytest.mark.skipif(
    not (SHIM.exists() and can_unshare()),
    reason="needs make all, and root allowed to make a network namespace (unshare -n)")

PY = REPO / ".venv" / "bin" / "python"
APP_SOURCES_WINDOW = 100  # firmware/app.h: a fault lasts at least until a quiet window

# Runs inside the namespace, over the stand-in: starts the first host_sim hil, waits until its
# firmware's frames are on the bus, then does ACTION (the second hil, or a rogue plant), and
# prints what it saw as JSON.
SCRIPT = textwrap.dedent("""
    import json, subprocess, sys, time
    import can
    sys.path.insert(0, {repo!r})
    from host_sim.bus import protocol
    out, action, mode = sys.argv[1], sys.argv[2], sys.argv[3]
    # the second run must start and listen while the first goes on: 20 s of it, time enough
    # on a loaded machine (the rogue needs 1 s)
    STEPS = {{"second": "4000", "rogue": "1500"}}
    first = subprocess.Popen([sys.executable, "-m", "host_sim", "hil", "--mode", mode,
                              "--case", "adapt_sw", "--steps", STEPS[action], "--rate", "200",
                              "-q",
                              "--no-bus-log", "--out", out + "/first"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bus = can.Bus(interface="socketcan", channel="vcan0", receive_own_messages=False)
    samples = 0
    while samples < 20:  # the first run's plant is sending: it is running
        msg = bus.recv(60.0)
        assert msg is not None, "the first run never sent a sample"
        samples += msg.arbitration_id == 0x100
    res = {{}}
    if action == "second":
        second = subprocess.run([sys.executable, "-m", "host_sim", "hil", "--mode", mode,
                                 "--steps", "50", "-q", "--no-bus-log", "--out",
                                 out + "/second"], capture_output=True, text=True)
        res["second"] = [second.returncode, second.stdout, second.stderr]
    else:  # a rogue plant: its own counters (100 ahead) and time, every 2 ms for 1 s
        for k in range(500):
            for m in protocol.sample_frames((k + 100) & 0xFF, 5_000_000 + 2000 * k,
                                            [0.1, 0.0]):
                bus.send(m)
            time.sleep(0.002)
    bus.shutdown()
    o, e = first.communicate(timeout=600)
    res["first"] = [first.returncode, o, e]
    print(json.dumps(res))
""")


def _run(tmp_path: Path, action: str, mode: str) -> dict:
    """SCRIPT in a private network namespace with the stand-in's hub."""
    script = tmp_path / "two.py"
    script.write_text(SCRIPT.format(repo=str(REPO)))
    sh = (f"ip link set lo up; {HUB} >/dev/null & hub=$!; sleep 0.2; "
          f"LD_PRELOAD={SHIM} RBFCTL_TRANSPORT=canshim {PY} {script} {tmp_path} {action} "
          f"{mode}; rc=$?; kill $hub; wait $hub; exit $rc")
    proc = subprocess.run(["unshare", "-n", "sh", "-c", sh], capture_output=True, text=True,
                          timeout=900, cwd=REPO)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return dict(json.loads(proc.stdout.strip().splitlines()[-1]))


def test_a_second_hil_on_a_busy_bus_is_refused_and_the_first_is_unharmed(tmp_path) -> None:
    """The second run exits 2 with one line naming the ids it heard and what to do, and starts
    nothing (no output folder); the first runs to its end, with no two-sources fault and no
    counter rejected."""
    res = _run(tmp_path, "second", "realtime")
    rc, _out, err = res["second"]
    assert rc == 2, err
    line = [x for x in err.splitlines() if x.startswith("host_sim: error: ")]
    assert len(line) == 1 and "Traceback" not in err, err
    assert "vcan0 already carries the protocol's frames: " in line[0]
    for named in ("0x080 FW_SYNC", "0x100 PLANT_TIME", "0x180 FW_ACTUATOR"):
        assert named in line[0], line[0]
    assert "stop the other run, or use another channel (-c) or bus" in line[0]
    assert not (tmp_path / "second").exists()
    rc1, out1, err1 = res["first"]
    assert rc1 == 0, out1 + err1
    assert "TWO PRODUCERS" not in out1
    summary = json.loads((tmp_path / "first" / "adapt_sw_realtime.json").read_text())
    fw = summary["firmware"]
    # (its start may count restarts: sample 0 sent again until answered, more under load;
    # they are one start, not a second source)
    assert fw["source_faults"] == 0 and fw["bad_counter"] == 0, fw
    assert summary["steps"] == 4000


@pytest.mark.parametrize("mode", ["realtime", "lockstep"])
def test_a_second_producer_is_named_by_the_firmware(tmp_path, mode: str) -> None:
    """Samples of a rogue plant on the running run's bus: the firmware enters its two-sources
    fault (source_faults >= 1, counted in its summary), and host_sim hil says so in one line
    and exits 6; in lockstep the run still ends (the fault answers each sample, safely)."""
    res = _run(tmp_path, "rogue", mode)
    rc, out, err = res["first"]
    assert rc == 6, out + err
    two = [x for x in out.splitlines() if x.startswith("  TWO PRODUCERS: ")]
    assert len(two) == 1, out
    assert "the firmware saw samples from two sources" in two[0]
    summary = json.loads((tmp_path / "first" / f"adapt_sw_{mode}.json").read_text())
    fw = summary["firmware"]
    assert fw["source_faults"] >= 1 and fw["bad_counter"] > 10, fw
    assert summary["steps"] == 1500
    if mode == "realtime":  # the fault's periods are answered safely, not controlled
        assert summary["uncontrolled_periods_after_start"] >= APP_SOURCES_WINDOW, summary
