#!/usr/bin/env bash
# with-vcan.sh COMMAND [ARGS...]: run COMMAND where a SocketCAN interface vcan0 exists.
#   1. vcan0 already exists here: run COMMAND here.
#   2. it can be created here (root, vcan module): create it, run COMMAND here.
#   3. otherwise (no vcan in this kernel): run COMMAND inside tools/vm/run-in-vm.sh.
# Exits with COMMAND's status. RBFCTL_FORCE_VM=1 always takes the VM path.
# In the VM path the environment passes through: HIL_TIMEOUT (the limit on silence, seconds,
# default 1800, 0 none) and RBFCTL_VM_GRACE (how long the command may take to end after a
# signal); Ctrl-C reaches the command inside, which keeps its partial result (exit 130).
# See docs/emulated-kernel.md.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -z ${RBFCTL_FORCE_VM:-} ]]; then
  if ip link show vcan0 >/dev/null 2>&1; then
    echo "with-vcan: using this host's vcan0" >&2; exec "$@"
  fi
  if ip link add dev vcan0 type vcan 2>/dev/null && ip link set up vcan0 2>/dev/null; then
    echo "with-vcan: created vcan0 on this host" >&2; exec "$@"
  fi
  echo "with-vcan: this kernel has no vcan; running in an emulated kernel (tools/vm/run-in-vm.sh)" >&2
fi
exec tools/vm/run-in-vm.sh -- "$@"
