"""Campaigns: results independent of the workers and the chunking (embedded cluster with 1
and 2 workers, and a real dask scheduler with two dask workers on 127.0.0.1), worst runs
replayed exactly, the success bound."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import REPO
from host_sim.campaign import analysis, draws, engine
from host_sim.campaign import report as campaign_report
from host_sim.sil import scenario
from host_sim.sil.native import SilController
from host_sim.sil.runner import run_case

CAMPAIGN = REPO / "host_sim" / "campaigns" / "paper.toml"


def _small(runs: int = 6) -> dict:
    c = draws.load(CAMPAIGN)
    c.update(runs=runs, duration_s=0.4, transient_s=0.1, worst=2)
    c["sampling"].update(measurement_noise=[1e-4, 1e-3], reference_scale=[0.6, 1.0])
    return c


def _table(out) -> list[dict]:
    return pq.read_table(out / "runs.parquet").to_pylist()


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    out = tmp_path_factory.mktemp("one")
    engine.run(_small(), out, workers=1, progress=False)
    return out


def test_the_results_do_not_depend_on_the_workers(one_worker, tmp_path) -> None:
    engine.run(_small(), tmp_path, workers=2, progress=False)
    a, b = _table(one_worker), _table(tmp_path)
    assert len(a) == 6 and a == b
    assert len({r["p_m"] for r in a}) == 6  # the runs did draw different plants
    # and chunking is not what decides: a run is its own seed's, in a larger campaign too
    assert draws.sample(_small(), draws.setup(_small())[2], [-0.5, 0.0], 3)["values"] \
        == {k[2:]: v for k, v in a[3].items() if k.startswith("p_")}


def test_an_external_dask_scheduler_gives_the_same_table(one_worker, tmp_path) -> None:
    dask = str(REPO / ".venv" / "bin" / "dask")
    sfile = tmp_path / "scheduler.json"
    sched = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--scheduler-file", str(sfile)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        end = time.monotonic() + 60
        while not sfile.exists() and time.monotonic() < end:
            time.sleep(0.2)
        address = json.loads(sfile.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads",
                                   "1", "--no-dashboard", "--host", "127.0.0.1"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  cwd=REPO)
        from dask.distributed import Client
        with Client(address) as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "ext"
        s = engine.run(_small(), out, scheduler=address, progress=False)
        assert s["workers"] == 2
        assert _table(out) == _table(one_worker)
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
                p.wait(timeout=30)


def test_the_worst_runs_replay_exactly(one_worker) -> None:
    rows = {r["run"]: r for r in _table(one_worker)}
    summary = json.loads((one_worker / "summary.json").read_text())
    assert len(summary["worst"]) == 2
    for idx in summary["worst"]:
        sc = scenario.load(one_worker / "worst" / f"run-{idx:06d}.toml")
        r = run_case(sc, sc.case("adapt_sw"), SilController)
        after = r.t >= sc.transient_s
        assert np.max(np.abs(r.col("S")[after])) / 0.1 == rows[idx]["peak_S_over_S_LIM"]
        assert sc.disturbance["measurement_noise"] == [1e-4, 1e-3]
        assert sc.reference["amplitude"] == [0.5 * rows[idx]["reference_scale"]]
    assert all(x["agrees"] for x in summary["worst_replayed"])
    report = (one_worker / "report.md").read_text()
    assert "Clopper-Pearson 95%" in report and (one_worker / "campaign.png").exists()
    assert (one_worker / "worst.png").exists() and "2 of 2 give the campaign's peak" in report


def test_the_campaign_says_where_time_and_memory_went(one_worker) -> None:
    s = json.loads((one_worker / "summary.json").read_text())
    cost = s["cost_s"]
    # the library's msd plant compiles: controllers and plants run in one C loop (issue 23)
    assert s["loop"] == "compiled C"
    assert set(cost) == {"setup", "compiled loop", "metrics", "transfer, scheduling and idle"}
    assert cost["compiled loop"] > 0
    assert "the closed loops ran in compiled C" in (one_worker / "report.md").read_text()
    # the embedded cluster's processes are children of this one: more than one interpreter
    assert s["peak_rss_bytes"] > s["worker_peak_rss_bytes"] > 20 * 2**20
    rows = _table(one_worker)
    assert len({r["reference_scale"] for r in rows}) == 6
    assert all(0.6 <= r["reference_scale"] <= 1.0 for r in rows)


def test_measurement_noise_must_match_the_order(tmp_path) -> None:
    c = _small()
    c["sampling"]["measurement_noise"] = [1e-3]
    with pytest.raises(ValueError, match="needs 2 values"):
        draws.setup(c)


def test_clopper_pearson() -> None:
    lo, hi = analysis.clopper_pearson(40, 40)
    assert hi == 1.0 and lo == pytest.approx(0.0881 ** 0 * (0.025 ** (1 / 40)), rel=1e-9)
    lo, hi = analysis.clopper_pearson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / 10), rel=1e-9)
    lo, hi = analysis.clopper_pearson(5, 10)
    assert lo < 0.5 < hi and lo == pytest.approx(1 - hi, rel=1e-9)


def test_a_scenario_without_a_plant_file_is_refused(tmp_path) -> None:
    bad = tmp_path / "c.toml"
    sc = tmp_path / "s.toml"
    sc.write_text((REPO / "host_sim" / "scenarios" / "paper.toml").read_text()
                  .replace('model = "file"', 'model = "msd"\nm = 0.1\nb = 0.5\nk0 = 0.05\n'
                           'k1 = 5.0\nk = 1.0').replace('file = "../plants/msd.toml"\n', "")
                  .replace("parameters = { m = 0.1, b = 0.5, k0 = 0.05, k1 = 5.0, k = 1.0 }\n",
                           "").replace('params = "paper_params.json"', 'params = "'
                           + str(REPO / "host_sim" / "scenarios" / "paper_params.json") + '"'))
    bad.write_text(f'name = "x"\nscenario = "{sc}"\ncase = "adapt"\nruns = 2\n')
    with pytest.raises(ValueError, match="must be a plant file"):
        draws.setup(draws.load(bad))
    proc = subprocess.run([sys.executable, "-m", "host_sim", "campaign", str(bad), "--runs",
                           "0"], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert proc.returncode == 2 and "--runs: 0 is outside" in proc.stderr


def test_ctrl_c_keeps_the_finished_chunks(tmp_path) -> None:
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) in the middle of a
    campaign: exit 130, the finished chunks in runs.parquet, the report says it was
    interrupted, and no process prints a traceback."""
    import os
    import signal
    camp = tmp_path / "c.toml"
    camp.write_text(CAMPAIGN.read_text().replace('"../scenarios/paper.toml"', '"' + str(
        REPO / "host_sim" / "scenarios" / "paper.toml") + '"'))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "host_sim", "campaign", str(camp), "--runs",
                             "400", "--chunk", "2", "--workers", "2", "-q", "-o", str(out)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        end = time.monotonic() + 120
        while time.monotonic() < end and len(list((out / "parts").glob("*.parquet"))) < 2:
            time.sleep(0.2)
        assert len(list((out / "parts").glob("*.parquet"))) >= 2, "no chunk finished"
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    rows = _table(out)
    assert 4 <= len(rows) < 400 and len(rows) % 2 == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted_by"] == "SIGINT" and s["runs"] == len(rows)
    assert "(interrupted by SIGINT)" in (out / "report.md").read_text()


def test_failure_region_finds_the_deciding_quantity() -> None:
    """Runs fail exactly when q > 0.7; r is noise. The region puts q first, separating fully,
    with the failed runs' span above 0.7 and no failure in the lowest bins."""
    rng = np.random.default_rng(5)
    rows = [{"run": i, "p_q": float(q), "p_r": float(r), "p_fixed": 1.0,
             "passed": bool(q <= 0.7)} for i, (q, r) in enumerate(rng.uniform(0, 1, (200, 2)))]
    region = analysis.failure_region(rows)
    assert [x["quantity"] for x in region] == ["p_q", "p_r"]  # the fixed one says nothing
    q, r = region
    assert q["separation"] == 1.0 and r["separation"] < 0.25
    assert q["failed"][0] > 0.7 >= q["passed"][1] and q["failed_share"][:3] == [0.0, 0.0, 0.0]
    assert q["failed_share"][4] == 1.0
    assert analysis.failure_region([{**x, "passed": True} for x in rows]) == []


@pytest.fixture(scope="module")
def stressed(tmp_path_factory):
    """msd's mass range [0.08, 1.5] kg widened 1.5 times about its centre reaches -0.27 kg:
    those draws are not plants (g = k / m < 0). Short runs: most of the rest fail."""
    out = tmp_path_factory.mktemp("stressed")
    c = _small(24)
    c["sampling"]["stress"] = 1.5
    return out, engine.run(c, out, workers=1, progress=False)


def test_draws_that_are_not_plants_are_counted_not_run(stressed) -> None:
    out, s = stressed
    rows = _table(out)
    bad = [r for r in rows if r["not_a_plant"] is not None]
    assert bad and [r["run"] for r in bad] == [r["run"] for r in rows if r["p_m"] < 0]
    assert all(r["not_a_plant"].startswith("g = -") and r["peak_S_over_S_LIM"] is None
               and not r["passed"] for r in bad)
    assert all(r["peak_S_over_S_LIM"] is not None for r in rows if r["p_m"] > 0)
    assert s["not_plants"] == len(bad) and s["runs"] == 24 - len(bad)
    assert s["passed"] == sum(1 for r in rows if r["passed"])
    assert not set(s["worst"]) & {r["run"] for r in bad}
    assert f"- {len(bad)} draws were not plants the law can control (stress 1.5" in \
        (out / "report.md").read_text()


def test_the_report_shows_the_failure_region(stressed) -> None:
    out, s = stressed
    assert s["passed"] < s["runs"]
    text = (out / "report.md").read_text()
    assert "## Failure region" in text and (out / "failure_region.png").exists()
    table = [ln for ln in text.splitlines() if ln.startswith("| p_") or ln.startswith("| x0_")
             or ln.startswith("| dist") or ln.startswith("| ref")]
    assert [ln.split(" | ")[0][2:] for ln in table] == \
        [x["quantity"] for x in s["failure_region"]]


def test_a_worst_run_replays_in_ctl_replay(stressed) -> None:
    """The report's first two replay commands, run as printed: host_sim run records the
    inputs the controller saw (measurement noise included), and ctl_replay gives the same
    command on them, to the last bit."""
    out, s = stressed
    run = s["worst"][0]
    cmds = campaign_report.replay_commands(draws.load(CAMPAIGN), out, run)
    assert cmds[2].startswith("make hil SCENARIO=") and cmds[2].endswith("CASE=adapt_sw")
    assert cmds[0] in (out / "report.md").read_text()
    args = cmds[0].split()[4:]  # after "python -m host_sim run"
    subprocess.run([sys.executable, "-m", "host_sim", "run", *args, "-q", "--no-plots"],
                   cwd=REPO, check=True, timeout=120)
    params, inputs = cmds[1].split()[1], cmds[1].split()[3]
    with open(inputs) as f:
        rep = subprocess.run([str(REPO / "build" / "host" / "ctl_replay"), params], stdin=f,
                             capture_output=True, text=True, check=True, timeout=60)
    import csv
    import io
    got = [float(r["u"]) for r in csv.DictReader(io.StringIO(rep.stdout))]
    ran = [float(r["u"]) for r in csv.DictReader(open(Path(inputs).parent / "adapt_sw.csv"))]
    assert len(got) == len(ran) == 400 and got == ran


@pytest.mark.parametrize("path", sorted((REPO / "host_sim" / "campaigns").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_every_shipped_campaign_loads_and_runs(path, tmp_path) -> None:
    """Each shipped campaign file passes its schema, finds its scenario, plant and controller,
    and two of its runs go through the engine (chunk of 2, 0.2 s)."""
    c = draws.load(path)
    c.update(duration_s=0.2, transient_s=0.1)
    res = engine.run_chunk(c, 0, 2)
    assert [r["run"] for r in res["rows"]] == [0, 1]
    assert c["name"] == path.stem


def test_judge_names_every_criterion_a_run_fails() -> None:
    crit = {"s_factor": 1.0, "tracking_target": True, "no_numeric_fault": True,
            "no_clamp": True, "max_limited_share": 0.05}
    assert engine.judge(crit, 1e-3, 0.9, 5e-4, 0, 0, 0.0) == (True, None)
    assert engine.judge(crit, 1e-3, 1.2, 2e-3, 1, 3, 0.5) == (
        False, "peak |S|, target, numeric fault, clamp, saturation")
    assert engine.judge(crit, 1e-3, math.nan, 5e-4, 0, 0, 0.0) == (False, "peak |S|")
    assert engine.judge({**crit, "tracking_target": False, "no_clamp": False}, 1e-3, 0.9,
                        2e-3, 0, 3, 0.0) == (True, None)


def _with_target(folder: Path, rms_e_max: float) -> str:
    """A copy of the paper scenario in folder whose plant file (msd, otherwise unchanged)
    asks for an RMS e of rms_e_max m."""
    (folder / "scenarios").mkdir(parents=True)
    (folder / "plants").mkdir()
    src = REPO / "host_sim"
    shutil.copy(src / "scenarios" / "paper.toml", folder / "scenarios")
    shutil.copy(src / "scenarios" / "paper_params.json", folder / "scenarios")
    text = (src / "plants" / "msd.toml").read_text()
    assert "rms_e_max = 0.001\n" in text
    (folder / "plants" / "msd.toml").write_text(text.replace("rms_e_max = 0.001\n",
                                                             f"rms_e_max = {rms_e_max!r}\n"))
    return str(folder / "scenarios" / "paper.toml")


def test_the_plant_files_target_is_a_criterion(tmp_path) -> None:
    """A run whose RMS e misses the plant file's [target] fails for that alone (the other
    criteria made loose here: the short runs saturate at their start); with
    tracking_target = false the same runs pass."""
    c = _small(4)
    c["criteria"].update(s_factor=1e6, max_limited_share=1.0)
    c["scenario"] = _with_target(tmp_path / "loose", 1e3)
    rows = engine.run_chunk(c, 0, 4)["rows"]
    assert all(r["passed"] and r["target_met"] and r["failed_by"] is None for r in rows)
    c["scenario"] = _with_target(tmp_path / "tight", 1e-9)
    rows = engine.run_chunk(c, 0, 4)["rows"]
    assert all(not r["passed"] and not r["target_met"] and r["failed_by"] == "target"
               for r in rows)
    c["criteria"]["tracking_target"] = False
    rows = engine.run_chunk(c, 0, 4)["rows"]
    assert all(r["passed"] and not r["target_met"] and r["failed_by"] is None for r in rows)


def test_require_sets_the_exit_status(tmp_path) -> None:
    """python -m host_sim campaign exits 3 when the lower end of the pass rate's 95%
    interval is below --require (default 99 %: 20 runs that all pass show 83.16 %), 0 when
    it is not, and the report says which."""
    assert "max_limited_share = 0.05" in CAMPAIGN.read_text()
    f = tmp_path / "small.toml"
    f.write_text(CAMPAIGN.read_text().replace('scenario = "../scenarios/paper.toml"',
                                              f'scenario = "{REPO}/host_sim/scenarios/paper.toml"')
                 .replace("duration_s = 20.0", "duration_s = 0.4\ntransient_s = 0.1")
                 .replace("worst = 3", "worst = 0").replace("s_factor = 1.0", "s_factor = 1e6")
                 .replace("max_limited_share = 0.05", "max_limited_share = 1.0\n"
                          "tracking_target = false"))  # short runs: every run passes
    cmd = [sys.executable, "-m", "host_sim", "campaign", str(f), "--runs", "20", "--workers",
           "1", "-q", "-o", str(tmp_path / "out")]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 3, r.stderr
    assert "NOT accepted: the 95% lower bound of the pass rate, 83.16%, is below the 99% " \
        "required" in r.stdout
    assert "NOT accepted" in (tmp_path / "out" / "report.md").read_text()
    r = subprocess.run(cmd + ["--require", "80%"], cwd=REPO, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "accepted: the 95% lower bound of the pass rate, 83.16%, is at least the 80% " \
        "required" in r.stdout
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["accepted"] and summary["required_lower_bound"] == 0.8
