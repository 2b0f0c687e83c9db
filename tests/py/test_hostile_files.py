"""Files from someone else: every bad scenario, campaign, training file, PARAMS.json, plant
file named by a scenario and XCP secret gets one line naming the file, the table and the key
(and the parameter by name), quickly, exit status 2 from the command line, no traceback, no
hang, and nothing runs. Devices and FIFOs are read in a child process with its address space
bounded, so a reader without a bound fails there instead of taking this machine's memory."""
from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from host_sim.campaign import draws  # noqa: E402
from host_sim.design import training  # noqa: E402
from host_sim.plant.disturbance import make_disturbance  # noqa: E402
from host_sim.plant.from_scenario import make_plant  # noqa: E402
from host_sim.schemas import common as schema  # noqa: E402
from host_sim.schemas import training as training_schema  # noqa: E402
from host_sim.sil import scenario  # noqa: E402
from host_sim.support.files import PARAMS_LIMIT, TEXT_LIMIT  # noqa: E402
from host_sim.xcp import key  # noqa: E402

PARAMS = REPO / "host_sim" / "scenarios" / "paper_params.json"
TRAINING = REPO / "host_sim" / "scenarios" / "paper_train.toml"
MSD = REPO / "host_sim" / "plants" / "msd.toml"
ORDER_1 = REPO / "host_sim" / "plants" / "designs" / "cruise_params.json"
PY = [sys.executable, "-X", "faulthandler"]

SCENARIO = f"""duration_s = 0.2
substeps = 4
transient_s = 0.1
params = "{PARAMS}"
[plant]
model = "file"
file = "{MSD}"
parameters = {{ m = 0.1 }}
x0 = [-0.5, 0.0]
[reference]
amplitude = [0.5]
omega_rad_s = [1.0]
phase_rad = [0.0]
[disturbance]
sine_amplitude = [0.003]
sine_omega_rad_s = [7.0]
sine_phase_rad = [0.0]
[[cases]]
name = "a"
pulses = [{{ start_s = 0.1, end_s = 0.15, amplitude = 1.0, rise_s = 0.01 }}]
"""

CAMPAIGN = """name = "c"
scenario = "s.toml"
case = "a"
runs = 4
[sampling]
x0_spread = [0.01, 0.01]
"""


def _write(folder: Path, name: str, text: str, old: str = "", new: str = "") -> Path:
    """text with old replaced by new (once, and it must be there) written to folder/name."""
    assert old in text, old
    path = folder / name
    path.write_text(text.replace(old, new, 1) if old else text)
    return path


def _bounded() -> None:
    """In the child: at most 3 GiB of address space, its own process group."""
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def _child(args: list[str], cwd: Path, timeout: float = 60.0) -> tuple[int, str, float]:
    """Run args (bounded); (status, stderr, seconds). A child still running at the timeout is
    killed with its process group (the Dask workers of a campaign with it): status -9."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    start = time.monotonic()
    proc = subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, preexec_fn=_bounded, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        return -9, err + "\n(timed out)", time.monotonic() - start
    return proc.returncode, err, time.monotonic() - start


def _cli_error(cwd: Path, *args: str) -> str:
    """`python -m host_sim ARGS` must exit 2 with one line on stderr, 'host_sim: error:',
    without a traceback and within seconds; returns that line."""
    status, err, took = _child([*PY, "-m", "host_sim", *args], cwd)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert status == 2 and "Traceback" not in err and len(lines) == 1, (status, err[-2000:])
    assert lines[0].startswith("host_sim: error: "), lines
    assert took < 30, took
    return lines[0]


def _refused(call, *args, match: str, seconds: float = 3.0) -> None:
    """call(*args) raises one ValueError matching match, within seconds."""
    start = time.monotonic()
    with pytest.raises(ValueError, match=match) as info:
        call(*args)
    assert time.monotonic() - start < seconds
    assert "\n" not in str(info.value), str(info.value)


# ---- 1. every read is bounded: devices, FIFOs and oversized files -----------------------

@pytest.mark.parametrize("what", ["scenario", "--params", "scenario params", "scenario plant",
                                  "campaign", "campaign scenario", "campaign params",
                                  "training file"])
def test_a_device_is_refused_as_any_file(tmp_path, what: str) -> None:
    s = _write(tmp_path, "s.toml", SCENARIO)
    out = str(tmp_path / "out")
    if what == "scenario":
        args = ["run", "/dev/zero", "--out", out]
    elif what == "--params":
        args = ["run", str(s), "--params", "/dev/zero", "--out", out]
    elif what == "scenario params":
        _write(tmp_path, "s.toml", SCENARIO, f'params = "{PARAMS}"', 'params = "/dev/zero"')
        args = ["run", str(s), "--out", out]
    elif what == "scenario plant":
        _write(tmp_path, "s.toml", SCENARIO, f'file = "{MSD}"', 'file = "/dev/zero"')
        args = ["run", str(s), "--out", out]
    elif what == "campaign":
        args = ["campaign", "/dev/zero", "-o", out, "--workers", "1"]
    elif what == "training file":
        args = ["train", "/dev/zero", "-o", str(tmp_path / "p.json")]
    else:
        text = CAMPAIGN.replace('"s.toml"', '"/dev/zero"') if what == "campaign scenario" \
            else CAMPAIGN.replace("runs = 4", 'runs = 4\nparams = "/dev/zero"')
        c = _write(tmp_path, "c.toml", text)
        args = ["campaign", str(c), "-o", out, "--workers", "1"]
    line = _cli_error(tmp_path, *args)
    assert "/dev/zero: is a device" in line, line
    assert not (tmp_path / "out").exists() and not (tmp_path / "p.json").exists()


def test_a_fifo_does_not_hang_the_scenario_loader(tmp_path) -> None:
    fifo = tmp_path / "s.toml"
    os.mkfifo(fifo)
    line = _cli_error(tmp_path, "run", str(fifo), "--out", str(tmp_path / "out"))
    assert f"{fifo}: is a FIFO, not a scenario file" in line


@pytest.mark.parametrize("kind", ["scenario", "params", "plant"])
def test_an_oversized_file_names_the_limit(tmp_path, kind: str) -> None:
    pad = "#" * TEXT_LIMIT + "\n"
    if kind == "scenario":
        s = _write(tmp_path, "s.toml", pad + SCENARIO)
        _refused(scenario.load, s, match=rf"s\.toml: .*more than a scenario file may have "
                                         rf"\({TEXT_LIMIT} bytes\)")
    elif kind == "params":
        p = _write(tmp_path, "p.json", PARAMS.read_text() + " " * PARAMS_LIMIT)
        s = _write(tmp_path, "s.toml", SCENARIO, str(PARAMS), str(p))
        _refused(scenario.load(s).params,
                 match=rf"s\.toml: params: .*p\.json: .*\({PARAMS_LIMIT} bytes\)")
    else:
        plant = _write(tmp_path, "big.toml", pad + MSD.read_text())
        s = _write(tmp_path, "s.toml", SCENARIO, str(MSD), str(plant))
        _refused(scenario.load, s, match=rf"s\.toml: plant\.file: .*big\.toml: .*"
                                         rf"\({TEXT_LIMIT} bytes\)")


# ---- 2. TOML nested without end ---------------------------------------------------------

DEEP = {"arrays": "x = " + "[" * 5000 + "]" * 5000 + "\n",
        "inline tables": "x = " + "{ a = " * 3000 + "1" + " }" * 3000 + "\n"}


@pytest.mark.parametrize("how", sorted(DEEP))
@pytest.mark.parametrize("kind", ["scenario", "campaign", "training", "plant"])
def test_deep_nesting_is_an_error_not_a_recursion(tmp_path, kind: str, how: str) -> None:
    deep = DEEP[how]
    if kind == "scenario":
        _refused(scenario.load, _write(tmp_path, "s.toml", deep + SCENARIO),
                 match=r"s\.toml: .*nested 5000 deep|s\.toml: .*nested 3000 deep")
    elif kind == "campaign":
        _write(tmp_path, "s.toml", SCENARIO)
        _refused(draws.load, _write(tmp_path, "c.toml", deep + CAMPAIGN),
                 match=r"c\.toml: .*nested (5000|3000) deep")
    elif kind == "training":
        _refused(training.load_training_file,
                 _write(tmp_path, "t.toml", deep + TRAINING.read_text()),
                 match=r"t\.toml: .*nested (5000|3000) deep")
    else:
        plant = _write(tmp_path, "deep.toml", deep + MSD.read_text())
        _refused(scenario.load, _write(tmp_path, "s.toml", SCENARIO, str(MSD), str(plant)),
                 match=r"s\.toml: plant\.file: .*deep\.toml: .*nested (5000|3000) deep")


def test_deep_nesting_on_the_command_line(tmp_path) -> None:
    s = _write(tmp_path, "s.toml", DEEP["arrays"] + SCENARIO)
    line = _cli_error(tmp_path, "run", str(s), "--out", str(tmp_path / "out"))
    assert "nested 5000 deep, more than a scenario file may nest (64)" in line


# ---- 3. what a run cannot do ------------------------------------------------------------

BAD_SCENARIOS = [  # (old, new, where the message must point)
    ("duration_s = 0.2", "duration_s = 1e30", r"duration_s: .*at most 3\.6e\+10 s"),
    ("substeps = 4", "substeps = 1000000000", r"substeps: .*at most 1000"),
    ("transient_s = 0.1", "transient_s = 1e30", r"transient_s: .*duration_s"),
    ("start_s = 0.1, end_s = 0.15", "start_s = 1e30, end_s = 2e30",
     r"cases\[0\]\.pulses\[0\]\.start_s: .*duration_s"),
    ("end_s = 0.15", "end_s = 0.1", r"cases\[0\]\.pulses\[0\]\.end_s"),
    ("rise_s = 0.01", "rise_s = 1e30", r"cases\[0\]\.pulses\[0\]\.rise_s"),
    ("omega_rad_s = [1.0]", "omega_rad_s = [1e100]", r"reference\.omega_rad_s\[0\]"),
    ("amplitude = [0.5]", "amplitude = [1e300]", r"reference\.amplitude\[0\]: .*single"),
    ("sine_omega_rad_s = [7.0]", "sine_omega_rad_s = [1e100]",
     r"disturbance\.sine_omega_rad_s\[0\]"),
    # found by tests/py/test_files_property.py: each accepted, or another exception, before
    (f'file = "{MSD}"', 'file = "m\\u0000.toml"', r"plant\.(file\.)?file: a path cannot hold"),
    (f'file = "{MSD}"', f'file = "{"a" * 300}.toml"', r"plant\.file: .*File name too long"),
    (f'file = "{MSD}"', 'file = "loop.toml"', r"plant\.file: .*Too many levels of symbolic"),
    (f'file = "{MSD}"', 'file = "gone.toml"', r"plant\.file: .*gone\.toml: no such plant"),
    (f'file = "{MSD}"', 'file = "gone"', r"plant\.file: 'gone' is neither a plant file next "),
    ("x0 = [-0.5, 0.0]", "x0 = [-0.5]", r"plant\.x0: one value per state .*: 2, got 1"),
    ("[disturbance]", "[disturbance]\nmeasurement_noise = [1e-3]", r"disturbance\.measurement_n"),
    ("[disturbance]", "[disturbance]\nseed = -1", r"disturbance\.seed: "),
    ("[disturbance]", "[disturbance]\nnoise = 1e308", r"disturbance\.noise: at most 3\.40282e\+38"),
    ('name = "a"', 'name = "/tmp/a"', r"cases\[0\]\.name: names files of the output"),
]


@pytest.mark.parametrize("old, new, where", BAD_SCENARIOS)
def test_a_scenario_beyond_what_a_run_can_do_is_named(tmp_path, old, new, where) -> None:
    os.symlink("loop.toml", tmp_path / "loop.toml")
    _refused(scenario.load, _write(tmp_path, "s.toml", SCENARIO, old, new),
             match=r"s\.toml: " + where)


BAD_FOR_THE_PERIOD = [  # beyond what a run can do at the parameters' Ts = 1 ms
    ("duration_s = 0.2", "duration_s = 1e5",
     r"duration_s: 100000 s at ts_s = 0\.001 s is 100000000 steps, more than a run may "
     r"have \(10000000\)"),
    ('name = "a"', 'name = "a"\noverrides = { ts_s = 1e-9 }',
     r"cases\[0\]\.overrides\.ts_s: .*200000000 steps.*\(10000000\)"),
    ("omega_rad_s = [1.0]", "omega_rad_s = [1e4]",
     r"reference\.omega_rad_s\[0\]: .*Nyquist .*3141\.59"),
    ("amplitude = [0.5]\nomega_rad_s = [1.0]", "amplitude = [1e37]\nomega_rad_s = [100.0]",
     r"reference\.amplitude\[0\]: .*derivative"),
    ("sine_omega_rad_s = [7.0]", "sine_omega_rad_s = [1e5]",
     r"disturbance\.sine_omega_rad_s\[0\]: .*Nyquist .*12566\.4"),
    # found by test_files_property.py: each refused only by the run or another exception
    (f'params = "{PARAMS}"', 'params = "loop.toml"', r"params: .*Too many levels of symbolic"),
    (f'params = "{PARAMS}"', f'params = "{ORDER_1}"', r"params: the controller is of order 1, "
                                                       r"the plant of order 2"),
    ('name = "a"', 'name = "a"\noverrides = { k_s = "x" }', r"cases\[0\] \(a\), the .*: k_s"),
    ('name = "a"', 'name = "a"\noverrides = { switching_mode = "fast" }', r"cases\[0\] \(a\)"),
    ('name = "a"', f'name = "a"\noverrides = {{ ts_s = 1{"0" * 400} }}', r"cases\[0\] \(a\)"),
    ('name = "a"', 'name = "a"\noverrides = { ts_s = 5e-324 }', r"cases.*ts_s: .* inf steps"),
    ('name = "a"', 'name = "a"\noverrides = { k_s = 1979-05-27 }',
     r"cases\[0\]\.overrides: a value that is not a finite number"),
]


@pytest.mark.parametrize("old, new, where", BAD_FOR_THE_PERIOD)
def test_a_scenario_beyond_its_period_is_named(tmp_path, old, new, where) -> None:
    os.symlink("loop.toml", tmp_path / "loop.toml")
    sc = scenario.load(_write(tmp_path, "s.toml", SCENARIO, old, new))
    _refused(sc.params, match=r"s\.toml: " + where)


def test_an_endless_run_on_the_command_line_names_the_field(tmp_path) -> None:
    s = _write(tmp_path, "s.toml", SCENARIO, "duration_s = 0.2", "duration_s = 1e30")
    line = _cli_error(tmp_path, "run", str(s), "--out", str(tmp_path / "out"))
    assert "s.toml: duration_s: " in line and "Maximum allowed size" not in line
    s = _write(tmp_path, "s.toml", SCENARIO, "duration_s = 0.2", "duration_s = 1e5")
    line = _cli_error(tmp_path, "run", str(s), "--out", str(tmp_path / "out"))
    assert "s.toml: duration_s: 100000 s at ts_s = 0.001 s is 100000000 steps" in line
    assert not (tmp_path / "out").exists()


# ---- 4. a mistyped plant parameter is the scenario's mistake ----------------------------

def test_an_unknown_plant_parameter_is_reported_against_the_scenario(tmp_path) -> None:
    s = _write(tmp_path, "s.toml", SCENARIO, "{ m = 0.1 }", "{ m = 0.1, kl = 5.0 }")
    want = (r"s\.toml: plant\.parameters: unknown parameter 'kl'; did you mean 'k1'\? \(the "
            r"parameters of .*msd\.toml are b, k, k0, k1, m\)")
    _refused(scenario.load, s, match=want)
    line = _cli_error(tmp_path, "run", str(s), "--out", str(tmp_path / "out"))
    assert f"{s}: plant.parameters: unknown parameter 'kl'" in line
    _write(tmp_path, "s.toml", SCENARIO, "{ m = 0.1 }", "{ m = 0.1, kl = 5.0 }")
    _refused(draws.load, _write(tmp_path, "c.toml", CAMPAIGN), match=want, seconds=10)


def test_make_plant_names_the_table_and_the_closest_parameter() -> None:
    _refused(make_plant, {"model": "file", "file": "msd", "parameters": {"K0": 1.0}},
             match=r"plant\.parameters: unknown parameter 'K0'; did you mean 'k0'\?",
             seconds=10)


# ---- 5. campaign files ------------------------------------------------------------------

BAD_CAMPAIGNS = [  # (old, new, where the message must point)
    ("runs = 4", "runs = 4\nduration_s = 1e30", r"duration_s: .*at most 3\.6e\+10 s"),
    ("runs = 4", "runs = 4\nduration_s = 1e5",
     r"duration_s: 100000 s at ts_s = 0\.001 s is 100000000 steps"),
    ("runs = 4", "runs = 4\ntransient_s = 5.0", r"transient_s: .*duration_s"),
    ("[sampling]", "[sampling]\nstress = 1e300", r"sampling\.stress: .*at most 100"),
    ("x0_spread = [0.01, 0.01]", "x0_spread = [0.01, 0.01, 0.01]",
     r"sampling\.x0_spread: .*2 states"),
    ("x0_spread = [0.01, 0.01]", "x0_spread = [1e300, 0.0]", r"sampling\.x0_spread\[0\]"),
    ("[sampling]", "[sampling]\ndisturbance_scale = [0.0, 1e300]",
     r"sampling\.disturbance_scale"),
    ("[sampling]", "[sampling]\nreference_scale = [0.0, 1e300]", r"sampling\.reference_scale"),
    ("[sampling]", "[sampling]\nmeasurement_noise = [1e-3]",
     r"sampling\.measurement_noise needs 2 values"),
    ('case = "a"', 'case = "b"', r"case: .*s\.toml: no case 'b'; cases are a"),
    ('case = "a"', f'case = "{"b" * 5000}"', r"case: .*s\.toml: no case 'b{57}\.\.\.'; cases"),
    ('name = "c"', 'name = "../../c"', r"name: names files of the output"),
    ('scenario = "s.toml"', 'scenario = "s\\u0000.toml"', r"scenario: a path cannot hold a NUL"),
    ('scenario = "s.toml"', 'scenario = "loop.toml"', r"scenario: .*Too many levels of symb"),
]


@pytest.mark.parametrize("old, new, where", BAD_CAMPAIGNS)
def test_a_bad_campaign_is_refused_when_it_is_read(tmp_path, old, new, where) -> None:
    os.symlink("loop.toml", tmp_path / "loop.toml")
    _write(tmp_path, "s.toml", SCENARIO)
    _refused(draws.load, _write(tmp_path, "c.toml", CAMPAIGN, old, new),
             match=r"c\.toml: " + where, seconds=10)


def test_a_measurement_noise_of_minus_zero_is_zero(tmp_path) -> None:
    """numpy's uniform(-w, w) refused w = -0.0 (high - low < 0) in the first period."""
    sc = scenario.load(_write(tmp_path, "s.toml", SCENARIO, "[disturbance]",
                              "[disturbance]\nmeasurement_noise = [-0.0, 1e-3]"))
    assert make_disturbance(sc.disturbance, []).measured([0.0, 0.0])[0] == 0.0


def test_a_stressed_range_that_is_no_longer_finite_names_the_parameter(tmp_path) -> None:
    wide = _write(tmp_path, "wide.toml", MSD.read_text(), "range = [0.005, 0.06]",
                  "range = [-1e307, 1e307]")
    _write(tmp_path, "s.toml", SCENARIO, str(MSD), str(wide))
    c = _write(tmp_path, "c.toml", CAMPAIGN, "[sampling]", "[sampling]\nstress = 100.0")
    _refused(draws.load, c, match=r"c\.toml: sampling\.stress: 100 widens the range of "
                                  r"parameter 'k0' .* beyond the largest number", seconds=10)


def test_a_bad_campaign_on_the_command_line_starts_no_cluster(tmp_path) -> None:
    _write(tmp_path, "s.toml", SCENARIO)
    c = _write(tmp_path, "c.toml", CAMPAIGN, "[sampling]", "[sampling]\nstress = 1e300")
    line = _cli_error(tmp_path, "campaign", str(c), "-o", str(tmp_path / "out"),
                      "--workers", "1")
    assert f"{c}: sampling.stress" in line and not (tmp_path / "out").exists()


BAD_TRAINING = [  # (old, new, where the message must point)
    ("samples = [41, 41]", "samples = [100000, 100000]",
     r"network\.samples: 100000 x 100000 = 10000000000 training samples, more than a fit "
     r"takes \(250000\)"),
    ("grid = [4, 2]", "grid = [100, 100]", r"network\.grid: .*10000 neurons.*\(16\)"),
    ("ts_s = 0.001", "ts_s = 1e30", r"controller\.ts_s: "),
    ("omega_rad_s = [1.0]", "omega_rad_s = [1e100]", r"reference\.omega_rad_s\[0\]: "),
]


@pytest.mark.parametrize("old, new, where", BAD_TRAINING)
def test_a_training_file_beyond_what_a_fit_can_do_is_named(tmp_path, old, new, where) -> None:
    t = _write(tmp_path, "t.toml", TRAINING.read_text(), old, new)
    _refused(schema.validate, training_schema.TrainingFile, training.load_training_file(t), t,
             match=r"t\.toml: " + where)


def test_an_endless_fit_on_the_command_line_names_the_field(tmp_path) -> None:
    t = _write(tmp_path, "t.toml", TRAINING.read_text(), "samples = [41, 41]",
               "samples = [100000, 100000]")
    line = _cli_error(tmp_path, "train", str(t), "-o", str(tmp_path / "p.json"))
    assert f"{t}: network.samples: " in line and not (tmp_path / "p.json").exists()


# ---- 6. the XCP secret ------------------------------------------------------------------

def test_the_secret_file_is_bounded(tmp_path) -> None:
    big = _write(tmp_path, "s.hex", "00112233445566778899aabbccddeeff" + " " * TEXT_LIMIT)
    _refused(key.read_secret, big, match=r"s\.hex: .*more than a seed & key secret "
                                           r"file may have \(4096 bytes\)")
    code = "from host_sim.xcp import key; key.read_secret('/dev/zero')"
    status, err, took = _child([*PY, "-c", code], tmp_path)
    assert status == 1 and "ValueError: /dev/zero: is a device" in err, err[-2000:]
    assert took < 30
