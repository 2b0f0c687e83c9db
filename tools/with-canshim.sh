#!/usr/bin/env bash
# with-canshim.sh COMMAND [ARGS...]: run COMMAND over the CAN-socket stand-in (tools/canshim),
# for a kernel without SocketCAN: in a private network namespace, with the stand-in's hub
# running and every process's CAN_RAW sockets mapped onto it (LD_PRELOAD), so that
# `python -m host_sim hil` and build/host/firmware find "vcan0". A timing instrument, not CAN
# (no bit timing, no arbitration): figures measured with it say canshim. Needs root (for
# unshare -n) and `make all` (build/host/canshim.so, build/host/canshim_hub). Exits with
# COMMAND's status; 2 when the stand-in cannot run here. The documented way is tools/with-bus
# (no root, the host's network namespace, named buses: docs/bus.md); this one stays for runs
# that want a network namespace of their own.
set -euo pipefail
cd "$(dirname "$0")/.."
shim=$PWD/build/host/canshim.so
hub=$PWD/build/host/canshim_hub
if [[ $# -lt 1 ]]; then
  echo "usage: tools/with-canshim.sh COMMAND [ARGS...]  (for example: .venv/bin/python -m host_sim hil)" >&2
  exit 2
fi
if [[ ! -f $shim || ! -x $hub ]]; then
  echo "with-canshim: $shim or $hub is missing: run make all first" >&2
  exit 2
fi
if [[ -z ${RBFCTL_IN_NETNS:-} ]]; then
  if ! unshare -n true 2>/dev/null; then
    echo "with-canshim: cannot make a private network namespace (unshare -n): run as root" >&2
    exit 2
  fi
  exec unshare -n env RBFCTL_IN_NETNS=1 "$0" "$@"
fi
ip link set lo up
"$hub" >/dev/null 2>&1 &
hubpid=$!
trap 'kill "$hubpid" 2>/dev/null || true; wait "$hubpid" 2>/dev/null || true' EXIT
sleep 0.2
echo "with-canshim: CAN_RAW sockets go to the stand-in's hub (a timing instrument, not CAN)" >&2
rc=0
LD_PRELOAD=$shim RBFCTL_TRANSPORT=canshim "$@" || rc=$?
exit "$rc"
