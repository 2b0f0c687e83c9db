"""The bus recorder of a HIL run: every frame on the channel, in a process of its own."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import can

from host_sim.bus.channel import Bus, open_bus
from host_sim.bus.firmware import die_with_parent
from host_sim.bus.logs import LOG_SUFFIXES, mark_direction, write_logs


class BusRecorder:
    """Records every frame on the channel in a process of its own (so it never competes with
    the plant for the interpreter): host_sim.bus.canrec on SocketCAN, python-can's logger on other
    interfaces. A candump .log during the run, marked and converted to .asc, .blf and .mf4
    when it stops (write_logs)."""

    def __init__(self, bus: Bus, stem: Path, suffixes: tuple[str, ...] = LOG_SUFFIXES) -> None:
        self.stem = stem
        self.suffixes = tuple(x for x in LOG_SUFFIXES if x in suffixes or x == ".log")
        self.paths = [str(stem.with_suffix(s)) for s in self.suffixes]
        open_bus(bus.channel, bus.interface, bus.bitrate).shutdown()  # a clear error now
        Path(self.paths[0]).unlink(missing_ok=True)
        if bus.interface == "socketcan":  # host_sim.bus.canrec: standard library only, quick
            cmd = [sys.executable, "-m", "host_sim.bus.canrec", bus.channel, self.paths[0]]
        else:
            cmd = [sys.executable, "-m", "can.logger", "--interface", bus.interface,
                   "--channel", bus.channel, "--file_name", self.paths[0]]
            if bus.bitrate is not None:
                cmd += ["--bitrate", str(bus.bitrate)]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     text=True, preexec_fn=die_with_parent)
        deadline = time.monotonic() + 120.0  # the recorder is up once it has made its file
        while not Path(self.paths[0]).exists():
            if self.proc.poll() is not None:
                err = self.proc.stderr.read() if self.proc.stderr is not None else ""
                raise RuntimeError(f"the bus recorder failed: {err.strip()}")
            if time.monotonic() > deadline:
                self.proc.kill()
                raise RuntimeError(f"the bus recorder ({cmd[2]}) did not start within 120 s; "
                                   "run with --no-bus-log to go without a bus log")
            time.sleep(0.05)

    def close(self) -> None:
        """Stop the logger (SIGINT flushes its file), mark each frame's direction from this
        node's point of view (the plant's: its own frames Tx, the firmware's Rx, by the
        DBC's senders), and write the .log again with the .asc, .blf and .mf4 copies."""
        died = self.proc.poll()  # the logger must still be running: else the log is short
        if died is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if died is not None:
            err = self.proc.stderr.read() if self.proc.stderr is not None else ""
            raise RuntimeError(f"the bus recorder stopped during the run (exit {died}); "
                               f"{self.paths[0]} is incomplete: {err.strip()[-500:]}")
        msgs = [mark_direction(m) for m in can.LogReader(self.paths[0])]
        self.paths = write_logs(msgs, self.stem, self.suffixes)
