"""The plant compiled to C (host_sim.plant.compiled) and the chunk loop in C (host_sim.sil.chunk,
tools/c/ctl_chunk.c), issue 23: f and g give the one-run SIL's values bit for bit, and a
batch run by the C loop gives the numpy batch's metrics and counters bit for bit (the numpy
batch is the one-run SIL's trajectory: tests/py/test_batch.py)."""
from __future__ import annotations

import copy
import ctypes
import random

import numpy as np
import pytest

from host_sim.plant import compiled, plantfile
from host_sim.sil.batch import run_batch

F_EVERY = ("sin(x1)*cos(x2) - tan(x3/7) + tanh(a*x1) + atan(x2)/3 + exp(-x1**2) "
           "+ log(a + x2**2) + sqrt(a + Abs(x3)) - sign(x2)*pi + Min(x1, x2, b) + Max(x3, b) "
           "+ (a + x1**2)**b + x2**7/5040 + (a + Abs(x1))**(1/3) + log(a + x3**2, 10) "
           "- 3*x1/4")
EVERY_FUNCTION = f"""
name = "every_function"
description = "every function a plant expression may use, for the C printer"
source = "tests/py/test_compiled_plant.py"
order = 3
input = {{ name = "u", unit = "1" }}
states = [
  {{ name = "x1", unit = "1", region = [-3.0, 3.0] }},
  {{ name = "x2", unit = "1", region = [-3.0, 3.0] }},
  {{ name = "x3", unit = "1", region = [0.5, 3.0] }},
]

[dynamics]
f = "{F_EVERY}"
g = "a/(1 + x1**2) + 1/x3**3"

[parameters]
a = {{ nominal = 1.5, range = [1.0, 2.0], unit = "1" }}
b = {{ nominal = -0.25, range = [-0.5, 0.5], unit = "1" }}

[target]
text = "none"
rms_e_max = 0.1
"""


def _call(fn, order: int, x: list[float], p: list[float]) -> tuple[float, float]:
    X = (ctypes.c_double * order)(*x)
    P = (ctypes.c_double * max(1, len(p)))(*p)
    f, g = ctypes.c_double(), ctypes.c_double()
    fn(ctypes.addressof(X), ctypes.addressof(P), ctypes.addressof(f), ctypes.addressof(g))
    return f.value, g.value


def _same_as_one_run(model: plantfile.PlantModel, points: int = 3000) -> int:
    fn, how = compiled.load(model)
    assert fn is not None, how
    fm, gm = model.fast
    names = list(model.spec.parameters)
    nominal = model.nominal()
    rnd = random.Random(1)
    compared = 0
    for _ in range(points):
        x = [rnd.uniform(-3.0, 3.0) for _ in range(model.order)]
        p = [nominal[k] * rnd.uniform(0.5, 1.5) for k in names]
        try:
            want = (float(fm(*x, *p)), float(gm(*x, *p)))
        except (ValueError, ZeroDivisionError, OverflowError):
            continue  # Python raises where C gives inf or nan: the one-run SIL stops there
        got = _call(fn, model.order, x, p)
        assert got == want or (np.isnan(got) == np.isnan(want)).all(), (x, p, got, want)
        compared += 1
    return compared


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("RBFCTL_CACHE", str(tmp_path / "cache"))


@pytest.mark.parametrize("name", ["cruise", "dcmotor2", "dcmotor3", "heater", "maglev", "msd",
                                  "twomass"])
def test_every_library_plant_compiles_to_the_one_run_values(name: str) -> None:
    assert _same_as_one_run(plantfile.find(name)) > 2000


def test_every_function_an_expression_may_use_compiles_to_the_same_bits(tmp_path) -> None:
    path = tmp_path / "every.toml"
    path.write_text(EVERY_FUNCTION)
    model = plantfile.load(path)
    src, how = compiled.c_source(model)
    assert src is not None, how
    for word in ("pow(", "fabs(", "copysign(", "py_min(", "py_max(", "3.141592653589793"):
        assert word in src
    assert _same_as_one_run(model) > 2000


def test_the_cache_is_reused_and_a_second_load_compiles_nothing(tmp_path) -> None:
    model = plantfile.find("msd")
    assert compiled.load(model)[1] == "compiled C"
    assert compiled.load(model)[1] == "compiled C (cached)"
    assert len(list((tmp_path / "cache").glob("plant-*.so"))) == 1
    assert not list((tmp_path / "cache").glob("tmp*"))  # no half-built file left


def test_no_compiler_is_the_numpy_path_with_its_reason(monkeypatch) -> None:
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setenv("PATH", "/nonexistent")
    fn, how = compiled.load(plantfile.find("msd"))
    assert fn is None and how == "no C compiler (cc or $CC): the numpy path"


def test_the_c_loop_gives_the_numpy_batch_bit_for_bit(paper_scenario, paper_params) -> None:
    """Process and measurement noise, a pulse with a ramp, sines, scaled disturbances and
    reference amplitudes of their own, over more than one block of periods."""
    sc = copy.deepcopy(paper_scenario)
    sc.duration_s = 2.5  # 2,500 periods: three blocks of 1,024
    sc.transient_s = 0.5
    sc.disturbance = {**sc.disturbance, "noise": 0.5, "measurement_noise": [1e-3, 1e-2],
                      "sine_amplitude": [2.0], "sine_omega_rad_s": [3.0],
                      "sine_phase_rad": [0.1], "bias": 0.3}
    case = sc.case("pulse_fixed_sw")
    case.pulses = [{"start_s": 0.5, "end_s": 1.2, "amplitude": 60.0, "rise_s": 0.1}]
    model = plantfile.find("msd")
    values = [dict(sc.plant["parameters"]), {**sc.plant["parameters"], "m": 0.2},
              {**sc.plant["parameters"], "b": 0.3, "k1": 2.0},
              {**sc.plant["parameters"], "k1": 40.0}]
    kw = dict(params=paper_params, x0=np.array([[-0.5, 0.0], [-0.4, 0.1], [-0.5, 0.0],
                                                [0.3, -0.2]]),
              noise_seeds=[1, 1, 7, 9], dist_scale=np.array([1.0, 0.5, 1.1, 2.0]),
              amplitudes=np.array([[0.5], [0.3], [0.45], [0.5]]), keep=False)
    a = run_batch(sc, case, model, values, engine="numpy", **kw)
    b = run_batch(sc, case, model, values, engine="compiled", **kw)
    assert a.engine == "numpy (asked for)" and b.engine.startswith("compiled C")
    assert np.array_equal(a.metrics.peak_s, b.metrics.peak_s, equal_nan=True)
    assert np.array_equal(a.metrics.sum_e2, b.metrics.sum_e2, equal_nan=True)
    assert np.array_equal(a.metrics.limited, b.metrics.limited)
    assert a.metrics.n_after == b.metrics.n_after == 2000
    assert a.counters == b.counters
    assert a.metrics.limited.max() > 0  # the test reaches the limits it compares


def test_a_python_plant_keeps_the_numpy_path_and_says_so(paper_scenario, paper_params,
                                                         tmp_path) -> None:
    model = plantfile.find("msd")
    model = copy.copy(model)
    model.f_expr = None  # what a python = "module:Class" plant has
    sc = copy.deepcopy(paper_scenario)
    sc.duration_s = 0.2
    b = run_batch(sc, sc.case("pulse_fixed_sw"), model, [dict(sc.plant["parameters"])],
                  params=paper_params, keep=False)
    assert b.engine == 'numpy: a python = "module:Class" plant: the numpy path'
    with pytest.raises(ValueError, match="does not compile"):
        run_batch(sc, sc.case("pulse_fixed_sw"), model, [dict(sc.plant["parameters"])],
                  params=paper_params, keep=False, engine="compiled")
