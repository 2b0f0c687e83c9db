"""XCP on CAN master for the firmware, on pyxcp over python-can: measure, calibrate, DAQ.

The objects (names, addresses, types) come from the firmware ELF's DWARF (host_sim.xcp.a2l), the
same source as the A2L files, so `read("S")` reads what the A2L's MEASUREMENT S names.
Keys come from the secret file (host_sim.xcp.key). `python -m host_sim xcp --help` is the
command line; docs/xcp.md has the equivalent pyxcp configuration for other tools.
"""
from __future__ import annotations

import difflib
import logging
import math
import struct
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from host_sim.bus.firmware import FirmwareNotAnswering
from host_sim.support.paths import FIRMWARE
from host_sim.xcp import a2l
from host_sim.xcp.key import key_for, seed_n_key

DEFAULT_ELF = FIRMWARE
ID_CMD, ID_RES = 0x7F0, 0x7F1
TIMEOUT_S = 2.0  # the wait for each answer (`xcp --timeout`)
STOPPED = "the XCP slave stopped answering"  # after CONNECT was answered
RES_CALPAG, RES_DAQ = 0x01, 0x04


class XcpError(ValueError):
    """What the slave refused, with the XCP error's name (a ValueError: bad input to the
    firmware, which the command line reports as such)."""


class XcpNoAnswer(FirmwareNotAnswering):
    """No XCP slave answered a command within the timeout (no firmware on the bus, XCP off,
    other identifiers): the command line says so in one line, exit status 2."""


def _pyxcp() -> Any:
    """Import pyxcp without the rich traceback hook and pretty printer its __init__ installs
    (a user error must stay one line, not 120 of locals), with its logging silenced (the
    errors it logs are raised to us as well, and said once)."""
    hooks = sys.excepthook, sys.displayhook
    try:
        import pyxcp
    finally:
        sys.excepthook, sys.displayhook = hooks
    log = logging.getLogger("pyxcp")
    log.setLevel(logging.CRITICAL + 1)
    log.propagate = False
    return pyxcp


def no_answer(what: str, channel: str, cmd_id: int, res_id: int, timeout: float,
               lead: str = "no XCP slave answered") -> str:
    """The one line of an XcpNoAnswer."""
    return (f"{lead} {what} on {channel} (ids 0x{cmd_id:03X}/0x{res_id:03X}) "
            f"within {timeout:g} s: is the firmware running with XCP on (not --no-xcp, the "
            f"same --xcp-cmd-id/--xcp-res-id as --cmd-id/--res-id)? A slow link: --timeout")


def check_timeout(seconds: float) -> float:
    """seconds if it is a positive finite number, else a ValueError that says so."""
    if not (math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"--timeout {seconds:g}: give the seconds to wait for each answer, "
                         "a positive number (e.g. 2)")
    return seconds


def near_names(name: str, names: list[str]) -> str:
    """' (did you mean a, b?)' for the names close to name, or ''."""
    near = difflib.get_close_matches(name, names, n=6, cutoff=0.6)
    near += [n for n in names if n.lower().startswith(name.lower()[:3]) and n not in near]
    return f" (did you mean {', '.join(near[:6])}?)" if near else ""


def calibration(objects: dict[str, a2l.XcpObject], name: str) -> a2l.XcpObject:
    """The calibration object called name, or a ValueError naming the near ones."""
    cal = [n for n, o in objects.items() if o.calibration]
    if name in objects and not objects[name].calibration:
        raise ValueError(f"{name} is a measurement, not a calibration object; "
                         f"`xcp list` marks those that are 'cal'")
    if name not in objects:
        raise ValueError(f"no calibration object {name!r}{near_names(name, cal)}; "
                         "`xcp list` names them all")
    return objects[name]


def cal_value(o: a2l.XcpObject, text: str) -> float:
    """The value text gives the calibration object o, or a ValueError that names o and says
    what it takes."""
    unit = f" ({o.unit})" if o.unit else ""
    what = f"{o.name} takes a finite number{unit}"
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{o.name}={text}: {what}, e.g. {o.name}=20") from None
    limit = 3.4028234663852886e38 if o.fmt == "f" else math.inf
    if not math.isfinite(v) or abs(v) > limit:
        raise ValueError(f"{o.name}={text}: {what} (a float32)")
    if not o.lower <= v <= o.upper:
        raise ValueError(f"{o.name}={text}: outside {o.name}'s range [{o.lower:g}, "
                         f"{o.upper:g}]{' ' + o.unit if o.unit else ''} (the A2L's limits)")
    return v


def _master_config(channel: str, interface: str, cmd_id: int, res_id: int, timeout: float,
                   secret: bytes | None) -> SimpleNamespace:
    _pyxcp()
    from pyxcp.config import General, Transport
    from traitlets.config import Config
    c = Config()
    c.Transport.layer = "CAN"
    c.Transport.timeout = timeout
    c.Transport.Can.interface = interface
    c.Transport.Can.channel = channel
    c.Transport.Can.can_id_master = cmd_id
    c.Transport.Can.can_id_slave = res_id
    c.General.disable_error_handling = True  # errors are raised, not retried
    if secret is not None:
        c.General.seed_n_key_function = seed_n_key(secret)
    return SimpleNamespace(general=General(config=c), transport=Transport(config=c))


class Session:
    """One connection: `with Session("vcan0", secret=...) as s: s.read("S")`."""

    def __init__(self, channel: str, elf: str | Path = DEFAULT_ELF,
                 secret: bytes | None = None, interface: str = "socketcan",
                 cmd_id: int = ID_CMD, res_id: int = ID_RES, timeout: float = TIMEOUT_S,
                 policy: Any = None) -> None:
        _pyxcp()
        from pyxcp.master import Master

        from host_sim.bus.channel import open_bus
        check_timeout(timeout)
        self.objects = a2l.objects(elf)
        # Our own bus, handed to pyxcp: a bus pyxcp opens itself is bound before python-can
        # sets its kernel filter, and in between any frame on the bus is queued and read as
        # an answer or a DAQ packet (a stray firmware frame under load crashed pyxcp). With a
        # bus of ours pyxcp also filters in software, which catches those frames.
        self.bus = open_bus(channel, interface)  # a missing bus: say how to make one
        self.secret = secret
        self.where = (channel, cmd_id, res_id, timeout)
        cfg = _master_config(channel, interface, cmd_id, res_id, timeout, secret)
        try:
            self.master = Master("can", config=cfg, policy=policy,
                                 transport_layer_interface=self.bus)
        except BaseException:
            self.bus.shutdown()
            raise

    def __enter__(self) -> Session:
        from pyxcp.types import XcpTimeoutError
        self.master.__enter__()
        try:
            try:
                self.master.connect()
            except XcpTimeoutError:
                raise XcpNoAnswer(no_answer("CONNECT", *self.where)) from None
        except BaseException:
            self.master.__exit__(None, None, None)  # close the transport and its listener
            self.bus.shutdown()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self.master.disconnect()
        except Exception:  # noqa: BLE001 - the slave may have ended the session itself
            pass
        try:
            self.master.__exit__(None, None, None)
        finally:
            self.bus.shutdown()  # pyxcp leaves a bus it did not open to its owner

    def call(self, fn: Any, *args: Any) -> Any:
        """fn(*args), a pyxcp master's command: the slave's refusal is an XcpError, no answer
        an XcpNoAnswer, a frame pyxcp cannot parse an XcpError too."""
        from pyxcp.types import FrameSizeError, XcpResponseError, XcpTimeoutError
        try:
            return fn(*args)
        except XcpResponseError as e:
            raise XcpError(str(e)) from None
        except XcpTimeoutError:
            what = getattr(fn, "__name__", "a command")
            raise XcpNoAnswer(no_answer(what, *self.where, STOPPED)) from None
        except FrameSizeError as e:
            raise XcpError(f"a malformed answer: {e}") from None

    _call = call

    def unlock(self, resources: int = RES_CALPAG | RES_DAQ) -> int:
        """GET_SEED/UNLOCK each locked resource; returns the protection left (bits)."""
        if self.secret is None:
            raise XcpError("no secret: calibration and DAQ stay locked (--secret-file)")
        left = 0
        for r in (RES_CALPAG, RES_DAQ):
            if not resources & r:
                continue
            seed = self._call(self.master.getSeed, 0, r)
            if seed.length == 0:
                continue
            key = key_for(self.secret, bytes(seed.seed), r)
            status = self._call(self.master.unlock, len(key), key)
            left = (RES_CALPAG if status.calpag else 0) | (RES_DAQ if status.daq else 0)
        return left

    def obj(self, name: str) -> a2l.XcpObject:
        """The object called name, or a ValueError listing near names."""
        if name not in self.objects:
            raise ValueError(f"no XCP object {name!r}{near_names(name, list(self.objects))}")
        return self.objects[name]

    def read(self, name: str) -> Any:
        """The object's current value (SHORT_UPLOAD): a float or an int, or the bytes of a
        string (the EPK, fmt "48s")."""
        o = self.obj(name)
        return struct.unpack("<" + o.fmt, self.read_raw(o.address, o.size))[0]

    def read_raw(self, address: int, size: int) -> bytes:
        """size bytes at an address, in SHORT_UPLOADs of at most MAX_CTO - 1 = 7 bytes."""
        out = b""
        while len(out) < size:
            n = min(7, size - len(out))
            out += bytes(self._call(self.master.shortUpload, n, address + len(out), 0))
        return out

    def write(self, name: str, value: float) -> None:
        """DOWNLOAD a calibration value into the working page (the firmware checks the whole
        set and applies it at the next period, or refuses: XcpError)."""
        o = calibration(self.objects, name)
        value = cal_value(o, repr(float(value)))
        self._call(self.master.setMta, o.address, 0)
        self._call(self.master.download, struct.pack("<" + o.fmt, value))

    def set_page(self, page: int, ecu: bool = True, xcp: bool = True) -> None:
        """SET_CAL_PAGE: 0 reference (the configuration), 1 working."""
        mode = (0x01 if ecu else 0) | (0x02 if xcp else 0)
        self._call(self.master.setCalPage, mode, 0, page)

    def page(self, ecu: bool = True) -> int:
        """GET_CAL_PAGE of the ECU (or the XCP access)."""
        return int(self._call(self.master.getCalPage, 0x01 if ecu else 0x02, 0))
