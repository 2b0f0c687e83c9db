"""The plant's end of the bus in a HIL run: the scenario's plant, reference and disturbance,
the socket (read and written directly where it is SocketCAN), the counters of what went
wrong, and the firmware's telemetry, decoded after the run."""
from __future__ import annotations

import math
import socket
import struct
import time
from typing import Any

import can

from host_sim.bus import fastcodec
from host_sim.bus.channel import Bus, open_bus
from host_sim.bus.firmware import FirmwareNotAnswering
from host_sim.bus.protocol import Actuator, decode_actuator, decode_telemetry
from host_sim.plant.disturbance import make_disturbance
from host_sim.plant.from_scenario import make_plant
from host_sim.sil.reference_signal import make_reference
from host_sim.sil.scenario import Case, Scenario


class PlantNode:
    """The scenario's plant on the bus: its model, reference and disturbance, the socket, the
    counters of what went wrong, and the telemetry received. host_sim.bus.lockstep and
    host_sim.bus.realtime run the loops; host_sim.bus.hil.BusPlant puts them together."""

    def __init__(self, scenario: Scenario, case: Case, params: dict[str, Any],
                 bus: Bus | str) -> None:
        bus = Bus(bus) if isinstance(bus, str) else bus
        self.scenario, self.case, self.params = scenario, case, params
        self.plant, _ = make_plant(scenario.plant)
        self.n = self.plant.order
        self.ref = make_reference(scenario.reference)
        self.dist = make_disturbance(scenario.disturbance, case.pulses)
        self.ts = float(params["ts_s"])
        self.ts_us = int(round(self.ts * 1e6))
        self.bus = open_bus(bus.channel, bus.interface, bus.bitrate)
        self.telemetry: list[dict] = []
        self.outages = 0
        self.bad_sync = 0      # FW_SYNC frames with a bad CRC
        self.lost_sync = 0     # FW_SYNC counters skipped (periods the plant never saw)
        self.plant_cpu = 0.0   # real time: the plant's CPU time / wall time
        self.rt_settings: dict[str, str] = {}
        self.startup_resends = 0  # real time: sample 0 sent again before the first answer
        self.encoder = fastcodec.SampleEncoder(self.n)
        self._io: tuple[Any, Any] | None = None  # (send, recv) on the socket, made once
        self.raw_tlm: list[tuple[float, int, bytes]] = []  # telemetry, decoded after the run

    def close(self) -> None:
        """Release the bus."""
        self.bus.shutdown()

    def note(self, msg: can.Message) -> Actuator | None:
        act = decode_actuator(msg)
        if act is None:
            tlm = decode_telemetry(msg)
            if tlm is not None:
                self.telemetry.append({"t": msg.timestamp, "name": tlm[0], **tlm[1]})
        return act

    def wait_for_firmware(self, timeout_s: float = 10.0) -> None:
        """Wait for any FW_ACTUATOR frame (the firmware's heartbeat) before the first sample."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            msg = self.bus.recv(timeout=0.1)
            if msg is not None and self.note(msg) is not None:
                return
        raise FirmwareNotAnswering(f"no FW_ACTUATOR frame within {timeout_s:g} s: is the "
                                   "firmware running on this channel?")

    def send_sample(self, counter: int, t_us: int, x: list[float], flags: int) -> float:
        """Send one sample (the fast codec, straight on the socket); returns the send time
        (time.perf_counter, the clock of the received frames' times)."""
        send = self.io()[0]
        for fid, data in self.encoder.frames(counter, t_us, x, flags):
            send(fid, data)
        return time.perf_counter()

    def decode_telemetry(self, raw: list[tuple[float, int, bytes]],
                          t0_us: int = 0) -> None:
        """Telemetry frames kept raw in the loops, decoded after the run. Each group ends
        with FW_TLM_TIME; its TimeUs (unwrapped, minus t0_us) places the group's frames on
        the firmware's clock as "fw_t", in s: real time, the firmware's clock since the
        run's first FW_SYNC; lockstep, the controller's clock, which is plant time."""
        by_id = {m.frame_id: m for m in fastcodec.layouts().values()}
        time_id = fastcodec.layouts()["FW_TLM_TIME"].frame_id
        group: list[dict[str, Any]] = []
        epoch, last = 0, -1
        for t_rx, fid, data in raw:
            m = by_id.get(fid)
            if m is None or len(data) != 8:
                continue
            values = m.decode(data)
            item: dict[str, Any] = {"t": t_rx, "name": m.name, **values}
            self.telemetry.append(item)
            group.append(item)
            if fid == time_id:
                us = int(values["TimeUs"])
                if last >= 0 and us < last:
                    epoch += 1 << 32
                last = us
                for g in group:
                    g["fw_t"] = (epoch + us - t0_us) * 1e-6
                group = []
        for g in group:  # a group cut short by the end of the run
            g["fw_t"] = math.nan

    def io(self) -> tuple[Any, Any]:
        """(send, recv) on this node's socket, made once (see raw_io)."""
        if self._io is None:
            self._io = self.raw_io()
        return self._io

    def raw_io(self) -> tuple[Any, Any]:
        """send(id, payload) and recv(wait) -> (id, payload, perf_counter time) | None, where
        wait is False (poll) or True (up to 1 s): straight on python-can's SocketCAN socket
        where there is one (one syscall a frame, no Message objects), else through
        python-can."""
        sock = getattr(self.bus, "socket", None)
        if sock is not None:
            frame = struct.Struct("=IB3x8s")
            sock.settimeout(None)  # blocking, with the kernel's own 1 s receive time-out
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("ll", 1, 0))

            def send(fid: int, data: bytes) -> None:
                sock.send(frame.pack(fid, 8, data))

            def recv(wait: bool) -> tuple[int, bytes, float] | None:
                try:
                    raw = sock.recv(16, 0 if wait else socket.MSG_DONTWAIT)
                except (BlockingIOError, TimeoutError):
                    return None
                fid, dlc, data = frame.unpack(raw)
                if fid & 0xE0000000:  # error, remote or extended frame: not the protocol's
                    return (-1, b"", time.perf_counter())
                return fid, data[:dlc], time.perf_counter()
            return send, recv

        def send_can(fid: int, data: bytes) -> None:
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

        def recv_can(wait: bool) -> tuple[int, bytes, float] | None:
            msg = self.bus.recv(timeout=1.0 if wait else 0.0)
            if msg is None:
                return None
            if msg.is_error_frame or msg.is_extended_id or msg.is_remote_frame:
                return (-1, b"", time.perf_counter())
            return msg.arbitration_id, bytes(msg.data), time.perf_counter()
        return send_can, recv_can
