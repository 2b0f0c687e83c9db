"""The design check warns when one period's adaptation step can cross much of a box."""
from __future__ import annotations

import copy

from conftest import PAPER_PARAMS
from host_sim.design.gain_check import gain_warnings
from host_sim.sil import params as params_mod


def test_the_papers_g_gain_is_flagged_and_a_lower_one_is_not() -> None:
    p = params_mod.load(PAPER_PARAMS)
    w = gain_warnings(p)
    assert len(w) == 1
    assert w[0].startswith("g.gamma[0] = 2000: one period can move g.theta[0] by 1.8")
    assert "gamma <= 1.53e+03" in w[0]
    q = copy.deepcopy(p)
    q["g"]["gamma"] = 1500.0
    assert gain_warnings(q) == []


def test_an_f_gain_is_flagged_by_its_index() -> None:
    p = copy.deepcopy(params_mod.load(PAPER_PARAMS))
    p["f"]["gamma"] = [2000.0] * 9
    p["f"]["gamma"][3] = 1e6
    w = [x for x in gain_warnings(p) if x.startswith("f.")]
    assert len(w) == 1 and w[0].startswith("f.gamma[3] = 1e+06")
