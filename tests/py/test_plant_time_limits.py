"""The wall-clock limits of a plant file's load: the parse's alarm names the field and leaves
the caller's SIGALRM handler as it was, and HOST_SIM_TIME_SCALE (tools/vm sets 100 for the
emulated kernel) multiplies every limit, a bad value refused by name."""
from __future__ import annotations

import signal

import pytest
from test_plantfile_hostile import plant_text, write

from host_sim.plant import plantfile


@pytest.fixture(autouse=True)
def _unscaled_limits(monkeypatch) -> None:
    """The messages name the limits as written: no factor from the environment."""
    monkeypatch.delenv("HOST_SIM_TIME_SCALE", raising=False)


def test_the_parse_runs_under_a_time_limit_that_names_the_field(tmp_path, monkeypatch) -> None:
    """A limit too small for any parse: the error names the file and the field, and the
    SIGALRM handler before the load is the one after it."""
    from host_sim.plant import expressions
    monkeypatch.setattr(expressions, "PARSE_SECONDS", 1e-6)
    mine: list[object] = []

    def handler(*args: object) -> None:
        mine.append(args)

    old = signal.signal(signal.SIGALRM, handler)
    try:
        path = write(tmp_path, plant_text(f="-a*x1 - sin(x1)**3 + tanh(a*x1)"))
        with pytest.raises(ValueError, match=r"dynamics\.f: sympy took more than 1e-06 s"):
            plantfile.load(path)
        assert signal.getsignal(signal.SIGALRM) is handler
        assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    finally:
        signal.signal(signal.SIGALRM, old)
    assert mine == []


def test_host_sim_time_scale_lengthens_every_limit_and_a_bad_one_is_named(tmp_path,
                                                                        monkeypatch) -> None:
    """HOST_SIM_TIME_SCALE (tools/vm sets 100 for the emulated kernel) multiplies the limit,
    and the message gives the limit that held; a value that is no factor is refused by name
    before anything is parsed."""
    from host_sim.plant import expressions
    monkeypatch.setattr(expressions, "PARSE_SECONDS", 1e-6)
    path = write(tmp_path, plant_text(f="-a*x1 - sin(x1)**3 + tanh(a*x1)"))
    monkeypatch.setenv("HOST_SIM_TIME_SCALE", "4")
    with pytest.raises(ValueError, match=r"dynamics\.f: sympy took more than 4e-06 s"):
        plantfile.load(path)
    for bad in ("abc", "0.5", "nan", "1e9", "-3"):
        monkeypatch.setenv("HOST_SIM_TIME_SCALE", bad)
        with pytest.raises(ValueError, match=r"^HOST_SIM_TIME_SCALE=.*give a number from 1 to "
                                             r"1000"):
            plantfile.load(path)
    monkeypatch.setattr(expressions, "PARSE_SECONDS", 2.0)
    monkeypatch.setenv("HOST_SIM_TIME_SCALE", "100")
    assert plantfile.load(path).f_expr is not None
