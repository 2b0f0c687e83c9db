"""The CAN bus a run talks over: which one (Bus), opening it with an error that says how to
make one (open_bus), and where a measurement was taken (where_measured)."""
from __future__ import annotations

import os
import platform
from dataclasses import dataclass

import can


@dataclass
class Bus:
    """Which CAN bus a HIL run uses: python-can's interface, channel and bitrate."""

    channel: str = "vcan0"
    interface: str = "socketcan"
    bitrate: int | None = None




def open_bus(channel: str, interface: str = "socketcan", bitrate: int | None = None) -> can.BusABC:
    """A python-can bus (by default SocketCAN) on channel, with an error that says how to
    create the interface. bitrate goes to python-can where the interface takes one
    (SocketCAN's comes from 'ip link')."""
    if interface not in can.VALID_INTERFACES:
        raise ValueError(f"unknown python-can interface {interface!r}; python-can knows "
                         f"{', '.join(sorted(can.VALID_INTERFACES))}")
    kwargs: dict = {} if bitrate is None else {"bitrate": bitrate}
    try:
        return can.Bus(interface=interface, channel=channel, receive_own_messages=False,
                       **kwargs)
    except (OSError, can.CanError, ImportError) as exc:
        if interface != "socketcan":
            raise ValueError(f"cannot open python-can interface {interface!r} channel "
                             f"{channel!r}: {exc}") from None
        if os.environ.get("RBFCTL_TRANSPORT") == "canshim":
            bus = os.environ.get("CANSHIM_BUS") or "(unnamed)"
            raise ValueError(
                f"cannot open {channel!r} on the CAN-socket stand-in's bus {bus}: {exc}. Its hub "
                "is not running: a --bus NAME bus lasts as long as the tools/with-bus that "
                "started it; start that one first (docs/bus.md)") from None
        raise ValueError(
            f"cannot open SocketCAN interface {channel!r}: {exc}. Create a virtual one with "
            f"'ip link add dev {channel} type vcan && ip link set up {channel}' (as root, needs "
            "the vcan module), or, on a kernel without vcan, run the command under "
            "tools/with-bus (the CAN-socket stand-in, no root: docs/bus.md; make hil "
            "TRANSPORT=canshim does this for you)") from None


def where_measured() -> str:
    """Where this process runs: the emulated kernel of tools/vm/run-in-vm.sh, the CAN-socket
    stand-in (tools/canshim: on which bus, or in tools/with-canshim.sh's private network
    namespace), or this host's own vcan."""
    if os.environ.get("RBFCTL_TRANSPORT") == "canshim":
        bus = os.environ.get("CANSHIM_BUS")
        if os.environ.get("RBFCTL_IN_NETNS"):
            where = "in a private network namespace"
        elif bus:
            where = f"on bus {bus!r} (tools/with-bus)"
        else:
            where = "on the unnamed bus"
        return (f"canshim: CAN_RAW sockets mapped onto AF_UNIX datagrams {where}, host kernel "
                f"Linux {platform.release()} (a socket-level stand-in, not CAN: no bit timing, "
                "no arbitration, no error frames)")
    if os.environ.get("RBFCTL_IN_VM"):
        return f"vcan in an emulated kernel (qemu tcg, Linux {platform.release()})"
    return f"vcan on the host kernel (Linux {platform.release()})"
