"""The live view (host_sim/monitor/): its decoder places telemetry on the firmware's clock,
and the page, opened in headless Chromium, shows the data of a recorded log (or of a live
HIL run over the CAN-socket stand-in), with the limits drawn."""
from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import can
import pytest
from browser import chromium, count_color, screenshot

from conftest import REPO, can_unshare
from host_sim.bus import protocol
from host_sim.bus.logs import write_logs
from host_sim.monitor.telemetry import Telemetry

PARAMS = REPO / "host_sim" / "scenarios" / "paper_params.json"
S_BLUE = (0x1F, 0x77, 0xB4)
LIM_RED = (0xD6, 0x27, 0x28)


def _group(k: int, t: float, s: float, state: int, time_us: int) -> list[can.Message]:
    out = []
    for name, sig in [("FW_TLM_METRIC", dict(S=s, SDelta=0.5 * s)),
                      ("FW_TLM_CONTROL", dict(Uc=2 * s, Usw=0.1)),
                      ("FW_TLM_THETA", dict(Net=k % 2, Index=k % 9, Value=0.1 * (k % 9))),
                      ("FW_TLM_HEALTH", dict(FaultState=state)),
                      ("FW_TLM_TIME", dict(Counter=k & 255, TimeUs=time_us))]:
        m = protocol.encode(name, **sig)
        m.timestamp = t
        out.append(m)
    return out


def _log(tmp: Path, groups: int = 300, telemetry: bool = True) -> Path:
    msgs: list[can.Message] = []
    for k in range(groups):
        t = 50.0 + 0.01 * k
        s = 0.3 * math.sin(math.pi * 0.01 * k)
        if telemetry:
            msgs += _group(k, t, s, 0 if k < 200 else 2, 2_000_000 + 10_000 * k)
        act = protocol.encode("FW_ACTUATOR", Counter=k & 255, U=2 * s, Echo=0,
                            **protocol.status_signals(0))
        act.timestamp = t + 0.002
        msgs.append(act)
    return Path(write_logs(msgs, tmp / "run_bus")[2])  # the .blf


def test_the_decoder_places_groups_by_their_time_and_unwraps_it() -> None:
    tel = Telemetry()
    wrap = (1 << 32) - 5_000
    for k, us in enumerate([wrap, (wrap + 10_000) & 0xFFFFFFFF]):
        for m in _group(k, 10.0 + k, 0.1 * (k + 1), 2 * k, us):
            tel.feed(m)
    act = protocol.encode("FW_ACTUATOR", Counter=1, U=1.5, Echo=0, **protocol.status_signals(0))
    act.timestamp = 11.5
    tel.feed(act)
    since: dict[str, int] = {}
    d = tel.take(since)
    assert d["g"]["t"] == pytest.approx([0.0, 0.01])  # across the 32-bit wrap
    assert d["g"]["S"] == pytest.approx([0.1, 0.2]) and d["g"]["state"] == [0, 2]
    assert d["u"]["t"] == pytest.approx([0.51]) and d["u"]["u"] == [1.5]  # arrival, shifted
    assert d["theta"] == {(0, 0): 0.0, (1, 1): pytest.approx(0.1)}
    assert tel.take(since)["g"]["t"] == []  # nothing new


def _serve(args: list[str], env: dict | None = None) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "host_sim", "monitor", "--port", "0"] + args,
                            cwd=REPO, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stderr is not None
    line = proc.stderr.readline()
    m = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
    if m is None:
        proc.kill()
        raise AssertionError(f"monitor did not start: {line}{proc.stderr.read()}")
    return proc, m.group(1)


needs_browser = pytest.mark.skipif(chromium() is None, reason="needs chromium (tools/setup.sh)")


@needs_browser
def test_the_page_shows_a_recorded_log(tmp_path) -> None:
    """The S line and the +-S_LIM lines are drawn for a log with telemetry; a log without
    telemetry gives a page without the S line (only its legend swatch)."""
    counts = []
    for telemetry in (True, False):
        sub = tmp_path / str(telemetry)
        sub.mkdir()
        proc, url = _serve(["--log", str(_log(sub, telemetry=telemetry)), "--params",
                            str(PARAMS)])
        try:
            png = screenshot(url, sub / "page.png")
        finally:
            proc.terminate()
            proc.wait(timeout=20)
        counts.append((count_color(png, S_BLUE), count_color(png, LIM_RED)))
    (s_data, lim_data), (s_empty, _lim_empty) = counts
    assert s_data > 500 and lim_data > 500, counts
    assert s_empty < s_data / 10, counts




@needs_browser
@pytest.mark.skipif(not can_unshare(), reason="needs root allowed to unshare -n")
def test_the_page_follows_a_live_hil_run(tmp_path) -> None:
    """Live: the monitor on the channel while a real-time HIL run goes on (the CAN-socket
    stand-in, in a private network namespace): the page shows the run's S, and the limits
    read from the firmware over XCP."""
    shim, hub = REPO / "build" / "host" / "canshim.so", REPO / "build" / "host" / "canshim_hub"
    script = f"""
        ip link set lo up
        {hub} >/dev/null & hub=$!; sleep 0.2
        export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
        {sys.executable} -m host_sim monitor --port 0 2>{tmp_path}/mon.err & mon=$!
        sleep 3
        {sys.executable} -m host_sim hil --mode realtime --rate 200 --steps 1200 \
            --out {tmp_path}/hil -q --no-bus-log >/dev/null 2>{tmp_path}/hil.err &
        hilp=$!
        sleep 4
        env -u LD_PRELOAD {sys.executable} {Path(__file__).parent / 'browser.py'} \
            "$(grep -o 'http://[0-9.:]*/' {tmp_path}/mon.err)" {tmp_path}/page.png
        wait $hilp; kill -TERM $mon; wait $mon; kill $hub; wait $hub 2>/dev/null
    """
    r = subprocess.run(["unshare", "-n", "sh", "-c", script], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    assert (tmp_path / "page.png").exists(), r.stderr + (tmp_path / "mon.err").read_text()
    assert count_color(tmp_path / "page.png", S_BLUE) > 1000
    assert count_color(tmp_path / "page.png", LIM_RED) > 1000  # S_LIM, u_max over XCP


def test_a_designs_params_give_the_live_view_its_units_and_range(tmp_path) -> None:
    """--params of a design: S_LIM, the actuator's range [u_min, u_max] (the levitated ball's
    [0, 9], not +-9) and the plant's units for the axes; the paper's file: N and m/s."""
    from host_sim.design.designer import train
    from host_sim.monitor.telemetry import Telemetry, limits_from_params
    from host_sim.plant import plantfile
    from host_sim.sil import params as params_mod
    p = tmp_path / "maglev_params.json"
    params_mod.save(train(plantfile.find("maglev")).params, p)
    tel = Telemetry()
    limits_from_params(tel, p)
    d = tel.take({})
    assert (d["u_min"], d["u_max"]) == (0.0, 9.0) and d["s_lim"] == pytest.approx(1e-3)
    assert (tel.u_unit, tel.s_unit, tel.u_name) == ("A^2", "m/s", "coil current squared")
    paper = Telemetry()
    limits_from_params(paper, REPO / "host_sim" / "scenarios" / "paper_params.json")
    assert paper.take({})["u_min"] == -10.0 and (paper.u_unit, paper.s_unit) == ("N", "m/s")
