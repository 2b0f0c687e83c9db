"""DAQ over the pyxcp master (host_sim.xcp.master): a DAQ list of A2L objects on the firmware's
control-period event, its records kept in memory (DaqCollector), the bus load the firmware
counts for it, and one whole measurement (run_daq, `python -m host_sim xcp daq`).
"""
from __future__ import annotations

import logging
import threading
import time
from pathlib import Path
from typing import Any

from host_sim.xcp import a2l
from host_sim.xcp.master import (
    DEFAULT_ELF,
    ID_CMD,
    ID_RES,
    STOPPED,
    TIMEOUT_S,
    Session,
    XcpError,
    XcpNoAnswer,
    _pyxcp,
    near_names,
    no_answer,
)

# pyxcp's DAQ type names by struct format
_DAQ_TYPE = {"f": "F32", "d": "F64", "B": "U8", "b": "I8", "H": "U16", "h": "I16", "I": "U32",
             "i": "I32", "Q": "U64", "q": "I64"}


class DaqCollector:
    """A pyxcp on-line DAQ policy that keeps every record of one list in memory: values and,
    with timestamps, the firmware's clock (us, from the first record). Records lost: gaps in
    the firmware's `ticks` when the list carries it (pyxcp hands on complete records only, so
    a record with an ODT missing is a gap too), else gaps in the timestamps (which also count
    periods the firmware's loop skipped, when no event ran)."""

    def __init__(self, objects: list[a2l.XcpObject], period_us: int, prescaler: int = 1,
                 timestamps: bool = False, name: str = "rbfctl") -> None:
        _pyxcp()
        from pyxcp.daq_stim import DaqList, DaqOnlinePolicy
        from pyxcp.recorder import FrameCategory

        outer = self

        class _Policy(DaqOnlinePolicy):
            # pyxcp's C++ on-line policy dereferences its DAQ layout on every DAQ frame: one
            # fed before setup() has given it one (set_parameters) ends the process with a
            # segfault (pyxcp 0.29). Such a frame is not ours to decode: count it, drop it.
            def set_parameters(self, params: Any) -> None:
                super().set_parameters(params)
                outer.laid_out = True

            def feed(self, category: Any, counter: int, timestamp: int, payload: bytes) -> None:
                if category == FrameCategory.DAQ and not outer.laid_out:
                    outer.early += 1
                    return
                super().feed(category, counter, timestamp, payload)

            def initialize(self) -> None:
                pass

            def on_daq_list(self, daq_list: int, ts0: int, ts1: int, payload: list) -> None:
                outer._record(ts1, payload)  # ts1: the slave's timestamp, ts0 the arrival

            def finalize(self) -> None:
                pass

        for o in objects:
            if o.fmt not in _DAQ_TYPE:
                raise ValueError(f"{o.name} is not a number ({o.comment}): read it with "
                                 "`xcp read`; a DAQ list records numbers")
        self.names = [o.name for o in objects]
        self.lists = [DaqList(name=name, event_num=0, stim=False, enable_timestamps=timestamps,
                              measurements=[(o.name, o.address, 0, _DAQ_TYPE[o.fmt])
                                            for o in objects], priority=0, prescaler=prescaler)]
        self.policy = _Policy(self.lists, logger=logging.getLogger("pyxcp.daq"))
        self.policy.pid_off = False  # set from a pyxcp application config otherwise
        self.prescaler = prescaler
        self.step_us = period_us * prescaler
        self.timestamps = timestamps
        self.lock = threading.Lock()
        self.t_us: list[int] = []
        self.rows: list[list[float]] = []
        self.lost = 0
        self.laid_out = False  # the policy knows the list's layout (after setup())
        self.early = 0         # DAQ frames that came before it did, dropped
        self.bus_load = float("nan")  # run_daq: the firmware's bus load while the list ran
        self.overload = 0             # run_daq: DAQ packets the firmware could not queue
        self._tick = self.names.index("ticks") if "ticks" in self.names else None
        self._last: int | None = None

    def _record(self, ts_ns: int, payload: list) -> None:
        with self.lock:
            if self._tick is not None:
                mark, step = int(payload[self._tick]), self.prescaler
            else:
                mark, step = int(ts_ns) // 1000, self.step_us  # pyxcp gives nanoseconds
            if self._last is not None:
                self.lost += max(0, round(((mark - self._last) % (1 << 32)) / step) - 1)
            self._last = mark
            self.t_us.append(int(ts_ns) // 1000)
            self.rows.append([float(v) for v in payload])

    def odts(self) -> int:
        """ODTs (CAN frames) per record, as pyxcp laid the list out."""
        return len(self.lists[0].measurements_opt)

    def odts_lost(self) -> int:
        """ODTs lost: those of the records lost, and those the firmware could not queue."""
        return self.lost * self.odts() + self.overload

    def column(self, name: str) -> list[float]:
        """One signal's values, in record order."""
        k = self.names.index(name)
        with self.lock:
            return [r[k] for r in self.rows]


def frame_bits(dlc: int) -> int:
    """Worst-case bits of a standard CAN data frame of dlc bytes (firmware/comm/xcp.h)."""
    return 47 + 8 * dlc + (34 + 8 * dlc - 1) // 4


def daq_load_pct(col: DaqCollector, period_us: int, bitrate: int) -> float:
    """The bus load in percent the collector's list adds, as the firmware counts it."""
    bits = 0
    for j, odt in enumerate(col.lists[0].measurements_opt):
        dlc = 1 + (4 if (j == 0 and col.timestamps) else 0) + sum(e.length for e in odt.entries)
        bits += frame_bits(dlc)
    return 100.0 * bits / col.prescaler * (1e6 / period_us) / bitrate


def budget_text(s: Session, col: DaqCollector, period_us: int) -> str:
    """Why a list did not fit, in the firmware's own figures."""
    try:
        base, rate, top = s.read("bus_base_bits"), s.read("bus_bitrate"), s.read("bus_max_load")
        now = s.read("bus_load")
        add = daq_load_pct(col, period_us, int(rate))
    except Exception:  # noqa: BLE001 - the session may be gone
        return "the firmware refuses a DAQ configuration the bus could not carry"
    running = " and the running DAQ lists" if now > 100.0 * base / rate + 0.05 else ""
    verb = "take" if running else "takes"
    return (f"the control traffic{running} {verb} {now:.1f} % of {rate / 1e6:g} Mbit/s (worst "
            f"case); this list ({col.odts()} ODTs every {col.prescaler} period(s)) would add "
            f"{add:.1f} %, over the firmware's limit of {top} % (--xcp-max-load); use fewer "
            f"signals or --prescaler")


def run_daq(channel: str, names: list[str], seconds: float, secret: bytes,
            elf: str | Path = DEFAULT_ELF, period_us: int = 1000, prescaler: int = 1,
            timestamps: bool = False, interface: str = "socketcan", cmd_id: int = ID_CMD,
            res_id: int = ID_RES, timeout: float = TIMEOUT_S) -> DaqCollector:
    """Connect, unlock, run a DAQ list of names for seconds, stop; the records."""
    objs = a2l.objects(elf)
    unknown = [n for n in names if n not in objs]
    if unknown:
        raise ValueError(f"no XCP object {', '.join(unknown)}"
                         f"{near_names(unknown[0], list(objs))}")
    col = DaqCollector([objs[n] for n in names], period_us, prescaler, timestamps)
    with Session(channel, elf, secret, interface, cmd_id, res_id, timeout,
                 policy=col.policy) as s:
        from pyxcp.types import XcpTimeoutError
        s.unlock()
        try:
            col.policy.setup()
            col.policy.start()  # START_STOP_SYNCH: where the slave checks the bus budget
        except XcpTimeoutError:
            raise XcpNoAnswer(no_answer("the DAQ set-up", *s.where, STOPPED)) from None
        except Exception as e:  # noqa: BLE001 - pyxcp raises its own errors
            raise XcpError(f"DAQ refused: {e}; {budget_text(s, col, period_us)}") from None
        settle = min(0.5, seconds / 4)
        time.sleep(settle)
        col.bus_load = float(s.read("bus_load"))  # the firmware's worst case, with this list
        time.sleep(seconds - settle)
        s.call(col.policy.stop)
        time.sleep(0.05)  # the last packets in flight
        col.overload = int(s.read("xcp_daq_overload"))
    return col
