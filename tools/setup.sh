#!/usr/bin/env bash
# Set up a fresh Debian/Ubuntu machine for this project: system packages, then a Python
# virtual environment (.venv) from the pinned requirements.txt. Safe to run again.
#
#   tools/setup.sh            install everything
#   tools/setup.sh --no-apt   only (re)create .venv (system packages already present)
#   tools/setup.sh --help     say what it does, install nothing
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
  cat <<'EOF_USAGE'
usage: tools/setup.sh [--no-apt] | --help

Sets up this machine for the project (Debian/Ubuntu); safe to run again:
  1. the system packages below, with apt-get (as root, or through sudo)
  2. a Python virtual environment .venv (Python >= 3.11) with the pinned requirements.txt,
     and host_sim installed editable into it (the host-sim command)
  3. the host artefacts (make all) into build/host/
  4. where this kernel has no vcan: the emulated kernel of tools/vm/run-in-vm.sh, fetched
     now so that every target runs offline afterwards

Then activate the venv (. .venv/bin/activate) or call .venv/bin/python -m host_sim.

options:
  --no-apt   skip step 1 (the system packages are there already, or not root and no sudo)
  -h, --help print this and exit, installing nothing

environment:
  PYTHON     the interpreter that creates .venv (python3)

system packages:
EOF_USAGE
  printf '%s\n' "${APT_PACKAGES[*]}" | fold -s -w 92 | sed 's/^/  /; s/ *$//'
}

APT_PACKAGES=(
  build-essential make gcc            # host build
  libcmocka-dev                       # C unit tests
  libcjson-dev                        # PARAMS.json loader of the host tools
  cppcheck                            # static analysis in make test
  clang libclang-rt-dev               # libFuzzer (make fuzz; make test runs a short burst)
  valgrind                            # instruction counts in make bench
  gcc-arm-none-eabi libnewlib-arm-none-eabi   # firmware cross-compile check
  python3 python3-venv python3-pip    # host_sim
  can-utils                           # candump/cansend against a running HIL
  qemu-system-x86 busybox-static kmod # tools/vm/run-in-vm.sh: a kernel with vcan
  qemu-system-arm                     # make pil: the control core on an emulated Cortex-M4F
  chromium                            # the live view's test: a headless browser screenshot
  rt-tests                            # cyclictest: the machine's own timer latency in rtbench
  # make seedkey: the seed & key DLLs for Windows tools, 64 and 32 bit (the win32 thread
  # model only: about 610 MB installed, 105 MB fetched; gcc-mingw-w64 adds posix, 973 MB)
  gcc-mingw-w64-x86-64-win32 gcc-mingw-w64-i686-win32
)

say() { printf '[setup] %s\n' "$*"; }

NO_APT=0
for arg in "$@"; do
  case "$arg" in
    --no-apt) NO_APT=1 ;;
    -h|--help) usage; exit 0 ;;
    *) printf 'tools/setup.sh: unknown option %s (see tools/setup.sh --help)\n' "$arg" >&2
       exit 2 ;;
  esac
done

if ((NO_APT == 0)); then
  if [[ $(id -u) -eq 0 ]]; then SUDO=(); elif command -v sudo >/dev/null; then SUDO=(sudo); else
    say "not root and no sudo: install these packages by hand, then run $0 --no-apt:"
    say "  ${APT_PACKAGES[*]}"; exit 1
  fi
  missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    say "installing system packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    "${SUDO[@]}" apt-get update -qq
    "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    say "system packages present"
  fi
fi

PY=${PYTHON:-python3}
if ! "$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
  say "$PY is $("$PY" --version 2>&1); host_sim needs Python >= 3.11 (tomllib). Set PYTHON=..."
  exit 1
fi
if [[ ! -x .venv/bin/python ]]; then
  say "creating .venv with $("$PY" --version)"
  "$PY" -m venv .venv
fi
if ! .venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt; then
  say "pip install failed: is PyPI reachable? (see the messages above)"; exit 1
fi
# host_sim itself, editable: the host-sim command, and python -m host_sim from any folder
if ! .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -e .; then
  say "pip install -e . failed (see the messages above)"; exit 1
fi
say "python environment ready: .venv ($(.venv/bin/python --version))"
say "building host artefacts"
make -s all
# The emulated kernel that make hil and make test-hil boot where this kernel has no vcan:
# fetched now, so that every target runs on a machine that is offline after set-up.
if ! ip link show vcan0 >/dev/null 2>&1 && ! modprobe -n vcan >/dev/null 2>&1; then
  tools/vm/run-in-vm.sh --prepare || { say "could not prepare the emulated kernel (see above)"; exit 1; }
fi
say "done. Next: 'make paper' (reproduce the paper), 'make test', 'make bench'"
