"""Hardware-in-the-loop over SocketCAN: the firmware as its own process, the plant here.

Lockstep: the plant sends a sample (PLANT_TIME with its time + PLANT_X1..Xn), waits for the
FW_ACTUATOR frame that echoes the sample's counter, then integrates one period. The firmware's
tick is driven by the samples, so the run is the SIL run, number for number.
Real time: the firmware is the time master. Its periodic loop sends FW_ACTUATOR and then
FW_SYNC at each tick; on FW_SYNC the plant integrates one period with the command it holds,
samples and answers, and the firmware controls that sample at its next tick (the timing
diagram is in firmware/app.h and docs/hil.md). The plant's time is k Ts whatever the wall
clock does, so a run in which every period is controlled is the SIL run; the report counts
the periods that were not, the plant's answer times, the latency from sample to actuator
frame, the firmware's loop lateness and the plant's CPU share.
Every run records the bus (candump .log and .asc) beside the signals.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from host_sim.bus import lockstep, realtime
from host_sim.bus.bus_check import LISTEN_S, check_bus_free
from host_sim.bus.channel import Bus
from host_sim.bus.firmware import Firmware
from host_sim.bus.hil_output import save_result
from host_sim.bus.hil_result import HilResult
from host_sim.bus.logs import LOG_SUFFIXES
from host_sim.bus.node import PlantNode
from host_sim.bus.recorder import BusRecorder
from host_sim.sil import params as params_mod
from host_sim.sil.runner import case_params
from host_sim.sil.scenario import Case, Scenario
from host_sim.support.atomic import output_dir
from host_sim.support.interrupt import signals_deferred


class BusPlant(PlantNode):
    """The scenario's plant over the bus, in lockstep (run_lockstep) or real time
    (run_realtime)."""

    def run_lockstep(self, steps: int | None = None, answer_timeout_s: float = 2.0,
                     max_outage_s: float = 30.0, progress: bool = False,
                     on_step: lockstep.OnStep | None = None) -> HilResult:
        """Lockstep run (host_sim.bus.lockstep.run)."""
        return lockstep.run(self, steps, answer_timeout_s, max_outage_s, progress, on_step)

    def run_realtime(self, steps: int | None = None, progress: bool = False,
                     plant_rt: bool = True, rate_hz: float | None = None) -> HilResult:
        """Real-time run on the firmware's clock (host_sim.bus.realtime.run)."""
        return realtime.run(self, steps, progress, plant_rt, rate_hz)


def run_hil(scenario: Scenario, case: Case, bus: Bus | str, mode: str, out: Path,
            params: dict[str, Any] | None = None, steps: int | None = None,
            progress: bool = False, rate_hz: float | None = None,
            record: bool = True, plant_rt: bool = True,
            firmware_args: list[str] | None = None,
            log_formats: tuple[str, ...] = LOG_SUFFIXES, cpu: int | None = None,
            spin_us: int = 0, bus_check_s: float = LISTEN_S) -> HilResult:
    """Start the firmware, run the plant over the bus, stop the firmware, save everything.

    A signal (SIGINT, SIGTERM, SIGHUP while host_sim.support.interrupt.signals_interrupt()
    is active) ends the run early: the firmware and the bus logger are stopped all the same
    (the firmware writes its summary), and the partial result is saved as
    <case>_<mode>.partial.* with result.interrupted set. The children also die with this
    process if it is killed. firmware_args are passed on to build/host/firmware (for example
    its --xcp-* options); log_formats chooses the bus logs besides the .log (write_logs). cpu
    pins this process (the plant) for the run and the firmware (--cpu) to that CPU; spin_us
    is the firmware's --spin-us in real time. Both are recorded with the plant's real-time
    settings.

    Before anything starts, the bus is listened to for bus_check_s (check_bus_free) and a bus
    that already carries the protocol's frames is refused (BusBusy). The plant is made before
    the bus recorder and the firmware start, so the log begins with the run (in the emulated
    kernel making the plant takes tens of seconds)."""
    bus = Bus(bus) if isinstance(bus, str) else bus
    if bus.interface != "socketcan":
        raise ValueError(f"-i {bus.interface}: host_sim hil starts build/host/firmware, which "
                         "speaks SocketCAN only; use -i socketcan")
    affinity = os.sched_getaffinity(0)
    if cpu is not None and cpu not in affinity:
        raise ValueError(f"--cpu {cpu}: not a CPU this process may use (allowed: "
                         f"{','.join(str(c) for c in sorted(affinity))})")
    if bus_check_s > 0:
        check_bus_free(bus, bus_check_s)
    out = output_dir(out)
    region = scenario.region()  # before anything starts: a bad plant file is an error here
    p = case_params(scenario, case, params)
    p_path = out / f"{case.name}_{mode}_params.json"
    params_mod.save(p, p_path)
    recorder: BusRecorder | None = None
    fw: Firmware | None = None
    plant: BusPlant | None = None
    res: HilResult | None = None
    try:
        plant = BusPlant(scenario, case, p, bus)  # before the log and the firmware start
        if record:
            recorder = BusRecorder(bus, out / f"{case.name}_{mode}_bus", log_formats)
        extra = (["--rate", f"{rate_hz:g}"] if rate_hz and mode == "realtime" else []) + \
            (["--cpu", str(cpu)] if cpu is not None else []) + \
            (["--spin-us", str(spin_us)] if spin_us and mode == "realtime" else []) + \
            list(firmware_args or [])
        if cpu is not None:
            os.sched_setaffinity(0, {cpu})
        fw = Firmware(p_path, bus.channel, mode == "lockstep",
                      out / f"{case.name}_{mode}_fw.json", extra=extra)
        plant.wait_for_firmware()
        res = (plant.run_lockstep(steps, progress=progress) if mode == "lockstep"
               else plant.run_realtime(steps, progress=progress, plant_rt=plant_rt,
                                       rate_hz=rate_hz))
    finally:
        with signals_deferred():  # the clean-up finishes whatever arrives meanwhile
            os.sched_setaffinity(0, affinity)
            if plant is not None:
                plant.close()
            res_fw = fw.stop() if fw is not None else {}
            if recorder is not None:
                recorder.close()
            if res is not None:
                res.firmware = res_fw
                res.rt_settings["CPU"] = (f"plant and firmware on CPU {cpu} only"
                                          if cpu is not None else "any (not pinned)")
                if mode == "realtime":
                    res.rt_settings["firmware spin"] = (
                        f"busy-waits the last {spin_us} us before each tick" if spin_us
                        else "off (sleeps to each tick)")
                res.bus_logs = recorder.paths if recorder is not None else []
                res.region = region
                save_result(res, out)
    assert res is not None
    return res

