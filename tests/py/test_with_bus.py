"""tools/with-bus, the one way to a CAN bus where the kernel has no vcan (docs/bus.md): no root
and no network namespace of its own; two sessions on one named bus hear each other, the first
starts the hub and reports its count; the command's status passes through; its errors are one
line, exit 2."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from conftest import HUB, REPO, SHIM

WITH_BUS = REPO / "tools" / "with-bus"
pytestmark = pytest.mark.skipif(not (SHIM.exists() and HUB.exists()), reason="needs make all")

LISTEN = textwrap.dedent("""
    import socket, struct, sys
    F = struct.Struct("=IB3x8s")
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind(("vcan0",))
    s.settimeout(30)
    print("listening", flush=True)
    fid, _, data = F.unpack(s.recv(16))
    print("heard", hex(fid), data.hex(), flush=True)
    s.send(F.pack(0x222, 8, bytes(8)))
""")
SPEAK = textwrap.dedent("""
    import socket, struct
    F = struct.Struct("=IB3x8s")
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind(("vcan0",))
    s.settimeout(30)
    s.send(F.pack(0x111, 8, bytes(range(8))))
    print("answer", hex(F.unpack(s.recv(16))[0]))
""")


def test_two_with_bus_sessions_on_one_named_bus_hear_each_other(tmp_path) -> None:
    """tools/with-bus --bus NAME twice, in this machine's own network namespace, without a
    namespace of their own: the first starts the hub, the second joins it, their frames
    cross; each exits with its command's status, and the first reports the hub's count."""
    (tmp_path / "listen.py").write_text(LISTEN)
    (tmp_path / "speak.py").write_text(SPEAK)
    bus = f"test-canshim-{os.getpid()}"
    first = subprocess.Popen([str(WITH_BUS), "--bus", bus, "--", sys.executable,
                              str(tmp_path / "listen.py")], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        assert first.stdout is not None
        assert first.stdout.readline() == "listening\n"
        second = subprocess.run([str(WITH_BUS), "--bus", bus, sys.executable,
                                 str(tmp_path / "speak.py")], capture_output=True, text=True,
                                timeout=60)
        out, err = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 0, second.stderr
    assert second.stdout == "answer 0x222\n"
    assert f"with-bus: joined bus {bus}" in second.stderr
    assert first.returncode == 0, err
    assert out == "heard 0x111 0001020304050607\n"
    assert f"with-bus: bus {bus}: canshim_hub: 2 frames forwarded, 0 dropped" in err


def test_with_bus_passes_the_status_and_says_what_is_wrong(tmp_path) -> None:
    """with-bus exits with its command's status on a private bus whose hub it stops; --help
    is the usage (exit 0); no command, an unknown option, a bad bus name and a tree without
    make all's stand-in are each one line and exit 2."""
    r = subprocess.run([str(WITH_BUS), "sh", "-c", 'echo "$RBFCTL_TRANSPORT $CANSHIM_BUS"; '
                        "exit 7"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 7, r.stderr
    transport, bus = r.stdout.split()
    assert transport == "canshim" and bus.startswith("private-")
    assert f"with-bus: bus {bus}: canshim_hub: 0 frames forwarded, 0 dropped" in r.stderr
    h = subprocess.run([str(WITH_BUS), "--help"], capture_output=True, text=True, timeout=10)
    assert h.returncode == 0 and h.stdout.startswith("usage: tools/with-bus [--bus NAME]")
    bare = tmp_path / "tree" / "tools"
    bare.mkdir(parents=True)
    (bare / "with-bus").write_bytes(WITH_BUS.read_bytes())
    (bare / "with-bus").chmod(0o755)
    for cmd, what in (([str(WITH_BUS)], "no COMMAND"),
                      ([str(WITH_BUS), "--nope", "true"], "unknown option --nope"),
                      ([str(WITH_BUS), "--bus", "a b", "true"], "bus name 'a b'"),
                      ([str(bare / "with-bus"), "true"], "is missing: run make all")):
        e = subprocess.run(cmd, capture_output=True, text=True, timeout=10)
        assert e.returncode == 2, cmd
        assert e.stderr.startswith("with-bus: error: ") and what in e.stderr, e.stderr
        assert len(e.stderr.splitlines()) == 1


def test_a_missing_bus_names_the_way_to_one() -> None:
    """Without a bus, a bus command's one-line error names tools/with-bus (no vcan here); on
    the stand-in with no hub on its bus, it says the hub is not running and why."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "RBFCTL_TRANSPORT", "CANSHIM_BUS")}
    cmd = [sys.executable, "-m", "host_sim", "xcp", "-c", "nosuchcan0", "read", "S"]
    plain = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO, env=env)
    assert plain.returncode == 2
    last = plain.stderr.strip().splitlines()[-1]
    assert last.startswith("host_sim: error: cannot open SocketCAN interface 'nosuchcan0'")
    assert "run the command under tools/with-bus" in last
    shim = dict(env, LD_PRELOAD=str(SHIM), RBFCTL_TRANSPORT="canshim",
                CANSHIM_BUS=f"nohub-{os.getpid()}")
    none = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO, env=shim)
    assert none.returncode == 2
    last = none.stderr.strip().splitlines()[-1]
    assert last.startswith(f"host_sim: error: cannot open 'nosuchcan0' on the CAN-socket "
                           f"stand-in's bus nohub-{os.getpid()}")
    assert "Its hub is not running" in last


def test_a_killed_with_bus_leaves_no_hub_behind() -> None:
    """with-bus killed outright (SIGKILL: no trap runs) still takes its hub with it: the
    bus's name is free again, and a new hub on it starts."""
    import signal
    import time
    bus = f"test-orphan-{os.getpid()}"
    wb = subprocess.Popen([str(WITH_BUS), "--bus", bus, "sleep", "30"],
                          stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert wb.stderr is not None
        assert wb.stderr.readline().startswith(f"with-bus: bus {bus} ")  # its hub is up
        os.kill(wb.pid, signal.SIGKILL)
        wb.wait(timeout=10)
        for _ in range(100):  # the hub's end follows its parent's within moments
            again = subprocess.Popen([str(HUB), "--bus", bus], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
            assert again.stdout is not None
            line = again.stdout.readline()
            if line.startswith(f"canshim_hub: ready on bus {bus}"):
                again.terminate()
                again.wait(timeout=10)
                break
            again.wait(timeout=10)
            assert again.returncode == 3
            time.sleep(0.05)
        else:
            raise AssertionError("the killed with-bus's hub still holds the bus")
    finally:
        os.killpg(wb.pid, signal.SIGKILL)  # its command (sleep), left without a parent


TRAPS = textwrap.dedent("""
    import signal, sys, time
    got = []
    signal.signal(signal.SIGTERM, lambda s, f: got.append("TERM"))
    print("ready", flush=True)
    for _ in range(300):
        if got:
            print("partial result written on SIG" + got[0], flush=True)
            sys.exit(143)
        time.sleep(0.02)
    sys.exit(0)
""")


def test_sigterm_to_with_bus_alone_reaches_the_command_and_its_status_comes_back() -> None:
    """kill (SIGTERM) to with-bus only, as a CI time-out sends it: the command gets the
    signal while it runs (bash would otherwise hold the trap until the command ended on its
    own), writes what it has, and its status, 143, is with-bus's."""
    import signal
    wb = subprocess.Popen([str(WITH_BUS), sys.executable, "-c", TRAPS],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True)
    try:
        assert wb.stdout is not None
        assert wb.stdout.readline().strip() == "ready"
        os.kill(wb.pid, signal.SIGTERM)
        out, err = wb.communicate(timeout=30)
    finally:
        if wb.poll() is None:
            os.killpg(wb.pid, signal.SIGKILL)
    assert "partial result written on SIGTERM" in out, (out, err)
    assert wb.returncode == 143, err
    assert "frames forwarded" in err  # the hub it started was stopped and reported


JOIN = ('import socket; s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW); '
        's.bind(("vcan0",)); print("joined")')


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to act as another user (setpriv)")
def test_another_users_bus_of_the_same_name_is_another_bus(tmp_path) -> None:
    """A named bus is its user's own: with this user's hub on bus NAME, a process of another
    user (nobody) asking for NAME finds no hub (ENODEV, as a missing interface) instead of
    joining silently; this user's own process joins."""
    bus = f"test-uid-{os.getpid()}"
    hub = subprocess.Popen([str(HUB), "--bus", bus], stdout=subprocess.PIPE, text=True)
    try:
        assert hub.stdout is not None
        assert hub.stdout.readline().startswith(f"canshim_hub: ready on bus {bus}")
        env = {**os.environ, "CANSHIM_BUS": bus, "LD_PRELOAD": str(SHIM)}
        mine = subprocess.run(["/usr/bin/python3", "-c", JOIN], env=env, capture_output=True,
                              text=True, timeout=30, cwd=tmp_path)
        other = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups",
                                "/usr/bin/python3", "-c", JOIN], env=env, capture_output=True,
                               text=True, timeout=30, cwd="/")
    finally:
        hub.terminate()
        hub.wait(timeout=10)
    assert mine.stdout.strip() == "joined", mine.stderr
    assert other.returncode != 0 and "No such device" in other.stderr, other.stderr
