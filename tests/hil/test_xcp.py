"""XCP on CAN against the firmware process over vcan, with pyxcp as the master (host_sim.xcp):
connect and unlock, every A2L object readable, DAQ in lockstep (one record per tick, none
lost) and in real time, calibration that changes the command at the next tick, and refusals
(wrong key, an address outside the table, an invalid parameter set) that leave the controller
running on its old parameters."""
from __future__ import annotations

import time

import numpy as np
import pytest

from conftest import CHANNEL, REPO, Rig
from host_sim.xcp import a2l, daq, master

SECRET = bytes.fromhex("8f14e45fceea167a5a36dedd4bea2543")
ELF = REPO / "build" / "host" / "firmware"


@pytest.fixture()
def secret_file(tmp_path):
    f = tmp_path / "xcp_secret.hex"
    f.write_text(SECRET.hex() + "\n")
    return f


@pytest.fixture()
def xrig(paper, tmp_path, secret_file):
    """A lockstep firmware with XCP (DAQ may take the whole bus: --xcp-max-load 100)."""
    r = Rig(paper, tmp_path, extra=["--xcp-secret-file", str(secret_file),
                                    "--xcp-max-load", "100"])
    yield r
    if r.fw.proc.poll() is None:
        r.stop()


def _session(**kw) -> master.Session:
    return master.Session(CHANNEL, ELF, **kw)


def _step(rig: Rig, x=(0.05, -0.2)) -> float:
    """One lockstep sample and its answer: the command u."""
    act = rig.answer(rig.sample(x))
    assert act is not None, "no FW_ACTUATOR answered the sample"
    return act.u


def test_connect_unlock_and_read_every_object(xrig) -> None:
    """Every MEASUREMENT and CHARACTERISTIC of the A2L is inside the firmware's access table
    and reads back what the firmware holds; calibration and DAQ unlock with the key."""
    for _ in range(3):
        _step(xrig)
    objs = a2l.objects(ELF)
    with _session(secret=SECRET) as s:
        assert s.master.identifier(1) == "rbfctl"
        st = s.master.getStatus().resourceProtectionStatus
        assert st.calpag and st.daq  # locked at CONNECT
        for name in objs:
            s.read(name)  # an address outside the table would raise XcpError
        assert s.read("controlled") == 3
        # running, or stale: reading takes longer than the lockstep time-outs allow
        assert s.read("fault_state") in (0, 2)
        assert s.read("k_s") == pytest.approx(xrig.params["k_s"], rel=1e-7)
        assert s.unlock() == 0
        st = s.master.getStatus().resourceProtectionStatus
        assert not st.calpag and not st.daq


def test_refusals_leave_the_controller_running_on_its_parameters(xrig) -> None:
    """A wrong key is refused and counted; an address outside the table (the secret itself)
    is refused; an invalid set (Phi above S_LIM) is refused; the controller keeps answering
    with the old parameters."""
    _step(xrig)
    with _session(secret=bytes(16)) as s:  # the wrong secret
        with pytest.raises(master.XcpError, match="ACCESS_LOCKED"):
            s.unlock()
    with _session(secret=SECRET) as s:
        assert s.read("xcp_bad_keys") == 1
        secret_at = a2l.member(ELF, "xcp.cfg.secret")
        with pytest.raises(master.XcpError, match="ACCESS_DENIED"):
            s.read_raw(secret_at, 4)  # the secret is in app_t, but in no object of the table
        with pytest.raises(master.XcpError, match="ACCESS_DENIED"):
            s.unlock()  # GET_SEED is refused for 10 s of the clock after a wrong key
    _step(xrig)  # still answering, and it controlled both samples
    summary = xrig.stop()
    assert summary["controlled"] == 2
    assert summary["xcp_bad_keys"] == 1 and summary["xcp_denied"] >= 1


def test_an_invalid_set_is_refused_and_a_valid_one_changes_the_command(paper, tmp_path,
                                                                       secret_file) -> None:
    """The actuator's range [u_min, u_max] narrowed below the command (both ends, written
    before one tick: one calibration): the next tick's command is at the new limit; phi
    above S_LIM: refused, the command unchanged; the estimates and the run go on."""
    rig = Rig(paper, tmp_path, extra=["--xcp-secret-file", str(secret_file)])
    try:
        x = (0.3, 0.0)  # far from the reference: a large command
        for _ in range(5):
            u = _step(rig, x)
        assert abs(u) > 0.5
        with _session(secret=SECRET) as s:
            s.unlock()
            phi, s_lim = s.read("phi"), s.read("s_lim")
            with pytest.raises(master.XcpError, match="OUT_OF_RANGE"):
                s.write("phi", 2.0 * s_lim)
            assert s.read("phi") == phi
            u_same = _step(rig, x)
            assert s.read("cal_applied") == 0
            assert s.read("u_max") == pytest.approx(rig.params["actuator"]["u_max"])
            new_max = 0.25 * abs(u_same)
            s.write("u_min", -new_max)  # u_min first: the range stays valid at every write
            s.write("u_max", new_max)  # takes effect at the next tick (a sample's, or a
            u_new = _step(rig, x)      # lockstep time-out's: tests/c/test_app_xcp.c has that)
            # one calibration, or two where a lockstep time-out's tick came between the two
            # writes (the emulated kernel runs at about 1.5 % of real speed)
            applied = s.read("cal_applied")
            assert applied in (1, 2)
            assert abs(u_new) <= new_max * (1 + 1e-6) and abs(u_new) < abs(u_same)
            s.set_page(0)  # back to the configuration: the old limit again
            u_back = _step(rig, x)
            assert abs(u_back) > new_max
        summary = rig.stop()
        assert summary["controlled"] == 8
        assert summary["cal_applied"] == applied + 1  # the range, then page 0 (not phi)
        assert "calibrations applied" in summary["stderr"]
    finally:
        if rig.fw.proc.poll() is None:
            rig.stop()


def test_daq_in_lockstep_gives_one_record_per_tick_and_loses_none(xrig) -> None:
    """A DAQ list (S and the tick counter: two ODTs, 98 % of 1 Mbit/s with the control
    traffic) on the control period's event: each lockstep tick is one record, in order."""
    col = daq.DaqCollector([a2l.objects(ELF)[n] for n in ("S", "ticks")], 1000)
    with _session(secret=SECRET, policy=col.policy) as s:
        s.unlock()
        col.policy.setup()
        col.policy.start()
        xs = [(0.01 * k, -0.1 + 0.002 * k) for k in range(60)]
        _step(xrig, xs[0])
        ticks0 = s.read("ticks")  # the first sample's tick, or a time-out tick after it
        for x in xs[1:]:
            _step(xrig, x)
        ticks1 = s.read("ticks")
        time.sleep(0.3 * xrig.pace)  # the last records still on their way
        col.policy.stop()
        assert s.read("xcp_daq_overload") == 0
    tick = np.array(col.column("ticks"))
    assert col.lost == 0
    assert set(range(ticks0, ticks1 + 1)) <= set(tick.astype(int).tolist())
    assert np.all(np.diff(tick) == 1)
    # each sample's tick brings a new S; a lockstep time-out tick (a slow emulator) repeats
    # the last one: from the first sample's S on, as many distinct S as samples. (Counted
    # from before the first sample, a time-out tick there added the S of no sample: 61.)
    s_of = dict(zip(tick.astype(int).tolist(), col.column("S")))
    got = {s_of[t] for t in range(ticks0, ticks1 + 1)}
    assert len(got) == len(xs)


def test_daq_in_real_time_loses_no_odt(paper, tmp_path, secret_file) -> None:
    """Real time (25 Hz in the emulated kernel, 1 kHz natively): the list runs on the
    firmware's own period with no record lost, and the bus budget refuses a list too big."""
    import os
    rate = "25" if os.environ.get("RBFCTL_IN_VM") else "1000"
    rig = Rig(paper, tmp_path, lockstep=False,
              extra=["--xcp-secret-file", str(secret_file), "--rate", rate, "--no-rt",
                     "--xcp-max-load", "100"])
    try:
        period_us = int(1e6 / float(rate))
        col = daq.run_daq(CHANNEL, ["S", "ticks"], 3.0, SECRET, ELF, period_us=period_us)
        assert len(col.rows) > 0 and col.lost == 0
        big = ["S", "S_Delta", "u", "u_c", "u_sw", "f_hat", "den", "theta_g_0"]
        with pytest.raises(master.XcpError, match="would add"):
            daq.run_daq(CHANNEL, big, 0.5, SECRET, ELF, period_us=1000)
    finally:
        rig.stop()
