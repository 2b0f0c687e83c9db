"""Bus logs as the ecosystem reads them: .log, .asc, .blf and .mf4 from one list of frames,
each read back by python-can with the direction kept (plant frames Tx, firmware frames Rx),
and the .mf4 decoded by asammdf with the DBC into physical signals with units."""
from __future__ import annotations

import can
import numpy as np

from host_sim.bus import protocol
from host_sim.bus.logs import mark_direction, write_logs


def _frames() -> list[can.Message]:
    db = protocol.database()
    act = db.get_message_by_name("FW_ACTUATOR")
    out = []
    for k in range(20):
        t = 1_000.0 + k * 1e-3
        for f in protocol.sample_frames(k, 1000 * k, [0.01 * k, -0.02 * k], 1):
            f.timestamp = t
            out.append(f)
        data = act.encode({"Counter": k, "Crc": 0, "U": 0.5 * k, "Echo": k,
                           **protocol.status_signals(4)},
                          strict=False)
        out.append(can.Message(arbitration_id=act.frame_id, data=data, is_extended_id=False,
                               timestamp=t + 2e-4))
    return [mark_direction(m) for m in out]


def test_every_format_reads_back_with_direction(tmp_path) -> None:
    msgs = _frames()
    paths = write_logs(msgs, tmp_path / "run_bus")
    assert [p[-4:] for p in paths] == [".log", ".asc", ".blf", ".mf4"]
    assert not list(tmp_path.glob("*.part"))
    for p in paths:
        back = list(can.LogReader(p))
        assert len(back) == len(msgs), p
        assert [m.arbitration_id for m in back] == [m.arbitration_id for m in msgs], p
        assert [bytes(m.data) for m in back] == [bytes(m.data) for m in msgs], p
        rx = {m.arbitration_id: m.is_rx for m in back}
        assert rx[0x100] is False and rx[0x180] is True, p  # the plant's view


def test_asammdf_decodes_the_mf4_with_the_dbc(tmp_path) -> None:
    from asammdf import MDF
    paths = write_logs(_frames(), tmp_path / "run_bus")
    mdf = MDF(paths[-1]).extract_bus_logging({"CAN": [(str(protocol.DBC), 0)]})
    u = [s for s in mdf.iter_channels() if s.name == "U"]
    assert len(u) == 1 and u[0].unit == "N"
    assert np.allclose(u[0].samples, 0.5 * np.arange(20), atol=1e-6)
    x1 = [s for s in mdf.iter_channels() if s.name == "X1"][0]
    assert np.allclose(x1.samples, 0.01 * np.arange(20), atol=1e-6)


def test_a_subset_of_formats_and_a_wrong_one(tmp_path) -> None:
    import pytest
    paths = write_logs(_frames(), tmp_path / "b", (".log", ".blf"))
    assert [p[-4:] for p in paths] == [".log", ".blf"]
    assert not (tmp_path / "b.mf4").exists()
    with pytest.raises(ValueError, match="log formats"):
        write_logs(_frames(), tmp_path / "c", (".log", ".csv"))


def test_the_mf4_starts_at_the_first_frame(tmp_path) -> None:
    """A log converted long after its run: asammdf shows its frames from 0 s, and the header's
    start time is the first frame's wall-clock time (python-can alone would take the time of
    the conversion, and the frames would sit at minus minutes)."""
    from datetime import UTC

    from asammdf import MDF
    msgs = _frames()
    t_first = 1.7e9 + 123.25  # a run at a fixed epoch time, converted now
    for m in msgs:
        m.timestamp = m.timestamp - 1_000.0 + t_first
    paths = write_logs(msgs, tmp_path / "run_bus", (".mf4",))
    mdf = MDF(paths[0])
    start = mdf.header.start_time
    assert start.tzinfo is not None
    assert abs(start.astimezone(UTC).timestamp() - t_first) < 1e-3
    decoded = mdf.extract_bus_logging({"CAN": [(str(protocol.DBC), 0)]})
    u = [s for s in decoded.iter_channels() if s.name == "U"][0]
    assert abs(u.timestamps[0] - 2e-4) < 1e-6  # the first actuator frame, 0.2 ms after x
    assert u.timestamps[-1] < 1.0
    back = list(can.LogReader(paths[0]))  # python-can's reader gives the epoch times back
    assert abs(back[0].timestamp - t_first) < 1e-3
    assert abs(back[-1].timestamp - msgs[-1].timestamp) < 1e-3
