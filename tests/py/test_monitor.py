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
    telemetry gives a page without the S line (only its legend swatch), once its document is
    idle."""
    counts = []
    for telemetry in (True, False):
        sub = tmp_path / str(telemetry)
        sub.mkdir()
        proc, url = _serve(["--log", str(_log(sub, telemetry=telemetry)), "--params",
                            str(PARAMS)])
        try:
            png = screenshot(url, sub / "page.png", column="S" if telemetry else None)
        finally:
            proc.terminate()
            proc.wait(timeout=20)
        counts.append((count_color(png, S_BLUE), count_color(png, LIM_RED)))
    (s_data, lim_data), (s_empty, _lim_empty) = counts
    assert s_data > 500 and lim_data > 500, counts
    assert s_empty < s_data / 10, counts


def _monitor(args: list[str], timeout: float = 120.0,
             env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "host_sim", "monitor"] + args, cwd=REPO,
                          capture_output=True, text=True, timeout=timeout, env=env)


@needs_browser
def test_screenshot_of_a_recorded_log_shows_its_data(tmp_path) -> None:
    """monitor --log --screenshot writes the PNG (whole: no temporary file left), says where
    on stdout and exits 0; the picture has the S line and the limits."""
    out = tmp_path / "shot.png"
    r = _monitor(["--log", str(_log(tmp_path)), "--params", str(PARAMS), "--screenshot",
                  str(out)])
    assert r.returncode == 0, r.stderr
    assert f"monitor: screenshot {out} (300 telemetry groups" in r.stdout
    assert count_color(out, S_BLUE) > 500 and count_color(out, LIM_RED) > 500
    assert sorted(f.name for f in tmp_path.iterdir() if f.name.endswith(".part")) == []


def _one_error(r: subprocess.CompletedProcess, *words: str) -> str:
    """The single `host_sim: error:` line of a run that exited 2, with these words."""
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("host_sim: error: "), r.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def _bad_logs(tmp: Path) -> dict[str, tuple[Path, str]]:
    """Files given as --log that are no bus log, and a word of what is wrong with each."""
    good = _log(tmp)                      # run_bus.blf, with .log, .asc and .mf4 beside it
    out: dict[str, tuple[Path, str]] = {}
    csv = tmp / "adapt_sw_realtime.csv"
    csv.write_text("t,S,u\n0.0,0.1,1.0\n0.001,0.2,1.1\n")
    out["signals csv"] = (csv, "no bus log")
    empty = tmp / "empty.blf"
    empty.write_bytes(b"")
    out["empty"] = (empty, "empty")
    for suffix in (".blf", ".asc"):
        src = good.with_suffix(suffix).read_bytes()
        cut = tmp / f"cut{suffix}"
        cut.write_bytes(src[: len(src) // 2 + 7])
        out[f"truncated {suffix}"] = (cut, "cut short")
    log = good.with_suffix(".log").read_bytes()
    cut_log = tmp / "cut.log"
    cut_log.write_bytes(log[: len(log) // 2 + 7])
    out["truncated .log"] = (cut_log, "cut short")
    mf4 = good.with_suffix(".mf4").read_bytes()
    cut_mf4 = tmp / "cut.mf4"
    cut_mf4.write_bytes(mf4[: len(mf4) // 2])
    out["truncated .mf4"] = (cut_mf4, "not a readable .mf4")
    text = tmp / "notes.log"
    text.write_text("t,S,u\n0,1,2\n")
    out["text as .log"] = (text, "not a readable .log")
    other = [can.Message(arbitration_id=0x7E0, data=bytes(8), timestamp=1.0 + 0.01 * k)
             for k in range(20)]
    from host_sim.bus.logs import write_logs
    out["another bus"] = (Path(write_logs(other, tmp / "other_bus")[2]), "none of them")
    return out


def test_a_file_that_is_no_bus_log_is_one_error_line(tmp_path) -> None:
    """--log with a signals CSV, an empty, a cut or a foreign file: exit 2 before serving, one
    line that names the file and what is wrong (no traceback, no page)."""
    for what, (path, word) in _bad_logs(tmp_path).items():
        r = _monitor(["--log", str(path), "--port", "0"], timeout=60)
        line = _one_error(r, str(path), word)
        assert "http://" not in r.stderr, (what, line)


def test_screenshot_errors_are_one_line(tmp_path) -> None:
    """--screenshot of a log without telemetry, or with no chromium on PATH (say to run
    tools/setup.sh): exit 2, one line, no picture."""
    out = tmp_path / "shot.png"
    no_tlm = _log(tmp_path, telemetry=False)
    if chromium() is not None:
        _one_error(_monitor(["--log", str(no_tlm), "--screenshot", str(out)]), str(no_tlm),
                   "no telemetry")
    import os
    env = dict(os.environ, PATH=str(Path(sys.executable).parent))
    _one_error(_monitor(["--log", str(no_tlm), "--screenshot", str(out)], env=env),
               "chromium", "tools/setup.sh")
    assert not out.exists()


def test_the_page_waits_for_the_data_before_the_picture() -> None:
    """The readiness probe asks the bokeh document for a named column's points, and -1 while
    the page has no idle document."""
    from host_sim.monitor.screenshot import points_js
    js = points_js("S")
    assert "Bokeh.documents" in js and "is_idle" in js and 'get("S")' in js


@needs_browser
@pytest.mark.skipif(not can_unshare(), reason="needs root allowed to unshare -n")
def test_the_page_follows_a_live_hil_run(tmp_path) -> None:
    """Live: monitor --screenshot on the channel while a real-time HIL run goes on (the
    CAN-socket stand-in, in a private network namespace): the picture shows the run's S, and
    the limits read from the firmware over XCP."""
    shim, hub = REPO / "build" / "host" / "canshim.so", REPO / "build" / "host" / "canshim_hub"
    script = f"""
        ip link set lo up
        {hub} >/dev/null & hub=$!; sleep 0.2
        export LD_PRELOAD={shim} RBFCTL_TRANSPORT=canshim
        {sys.executable} -m host_sim monitor -c vcan0 --screenshot {tmp_path}/page.png \
            --after 8 >{tmp_path}/mon.out 2>{tmp_path}/mon.err & mon=$!
        sleep 1
        {sys.executable} -m host_sim hil --mode realtime --rate 200 --steps 1200 \
            --out {tmp_path}/hil -q --no-bus-log >/dev/null 2>{tmp_path}/hil.err
        wait $mon; echo "monitor rc=$?"; kill $hub; wait $hub 2>/dev/null
    """
    r = subprocess.run(["unshare", "-n", "sh", "-c", script], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    err = (tmp_path / "mon.err").read_text()
    assert "monitor rc=0" in r.stdout, r.stdout + r.stderr + err
    assert f"monitor: screenshot {tmp_path}/page.png" in (tmp_path / "mon.out").read_text()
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
