"""build/host/firmware as a child process of a HIL run, which dies with its parent."""
from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path
from typing import Any

from host_sim.support.paths import FIRMWARE


class FirmwareNotAnswering(RuntimeError):
    """The firmware did not answer a sample in time."""


def die_with_parent() -> None:
    """In a child, before exec: receive SIGTERM when the parent dies, however it dies (even by
    SIGKILL), so that no firmware or logger keeps running as an orphan (Linux prctl)."""
    import ctypes
    pr_set_pdeathsig = 1
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)



class Firmware:
    """build/host/firmware as a subprocess."""

    def __init__(self, params_path: Path, channel: str, lockstep: bool, summary: Path,
                 extra: list[str] | None = None) -> None:
        if not FIRMWARE.exists():
            raise FileNotFoundError(f"{FIRMWARE}: not built; run 'make' first")
        self.summary = summary
        summary.unlink(missing_ok=True)
        cmd = [str(FIRMWARE), "-c", channel, "--params", str(params_path), "--summary",
               str(summary), "--quiet"] + (["--lockstep"] if lockstep else []) + (extra or [])
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, preexec_fn=die_with_parent)

    def stop(self, timeout: float = 10.0) -> dict[str, Any]:
        """SIGINT, wait, and return the summary (with its text in 'stderr')."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            _out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _out, err = self.proc.communicate()
        result: dict[str, Any] = {"exit": self.proc.returncode, "stderr": err}
        if self.summary.exists():
            result.update(json.loads(self.summary.read_text()))
        return result

    def kill(self) -> None:
        """Stop without a summary (to emulate a crash)."""
        self.proc.kill()
        self.proc.wait()
