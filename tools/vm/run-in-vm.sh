#!/usr/bin/env bash
# run-in-vm.sh [--timeout S] -- COMMAND [ARGS...]
# run-in-vm.sh --prepare      fetch the kernel and build the initramfs now, run nothing
#
# Runs COMMAND inside a Debian kernel booted under qemu (software emulation, -accel tcg) that
# has SocketCAN: the kernel's can, can-raw and vcan modules are loaded, vcan0 is created and
# up, and this machine's own root file system is mounted read-write over 9p and chrooted into,
# so COMMAND sees the same files, tools and .venv as here, in the current directory.
# Prints COMMAND's output and exits with its exit status (124 on time-out, 125 if the VM
# could not be set up).
#
# Inside, TMPDIR is a tmpfs of the VM (9p cannot truncate unlinked open files).
# Why: the kernel of these machines has no vcan ("ip link add dev vcan0 type vcan" fails).
# First use downloads the kernel package (apt-get download linux-image-*) into build/vm/;
# tools/setup.sh does it with --prepare, so that a machine offline after set-up can run it.
set -euo pipefail

TIMEOUT=1800
PREPARE=
while [[ $# -gt 0 ]]; do
  case "$1" in
    --timeout) TIMEOUT=$2; shift 2 ;;
    --prepare) PREPARE=1; shift ;;
    -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    *) break ;;
  esac
done
[[ $# -gt 0 || -n $PREPARE ]] || { echo "run-in-vm: no command given (see --help)" >&2; exit 125; }

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
VM=$ROOT/build/vm
mkdir -p "$VM"
die() { echo "run-in-vm: $*" >&2; exit 125; }
command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 missing: apt-get install qemu-system-x86 (tools/setup.sh does)"
applets=$( [[ -x /bin/busybox ]] && /bin/busybox --list 2>/dev/null || true )
[[ $'\n'$applets$'\n' == *$'\n'insmod$'\n'* ]] \
  || die "/bin/busybox (static) missing: apt-get install busybox-static (tools/setup.sh does)"

# ---- kernel: Debian's linux-image-amd64, unpacked -----------------------------------------
if [[ ! -f $VM/kernel.ready ]]; then
  resolve() { apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/{print $2; exit}'; }
  pkg=$(resolve)
  if [[ -z $pkg && $(id -u) -eq 0 ]]; then apt-get update -qq >/dev/null 2>&1 || true; pkg=$(resolve); fi
  [[ -n $pkg ]] || die "cannot resolve linux-image-amd64 (run apt-get update first)"
  echo "run-in-vm: fetching $pkg (first use only)" >&2
  rm -rf "$VM/deb" "$VM/kernel"; mkdir -p "$VM/deb"
  (cd "$VM/deb" && apt-get download "$pkg" >/dev/null 2>&1) || die "apt-get download $pkg failed"
  dpkg -x "$VM"/deb/*.deb "$VM/kernel"
  kv=$(ls "$VM/kernel/lib/modules" | head -n1)
  depmod -b "$VM/kernel" "$kv" || die "depmod failed (package kmod)"
  rm -rf "$VM/deb"
  touch "$VM/kernel.ready"
fi
KVER=$(ls "$VM/kernel/lib/modules" | head -n1)
VMLINUZ=$VM/kernel/boot/vmlinuz-$KVER
MODDIR=$VM/kernel/lib/modules/$KVER

# ---- initramfs: busybox, the modules (with their dependencies, in order), /init ------------
INITRD=$VM/initrd-$KVER.gz
if [[ ! -f $INITRD || $0 -nt $INITRD ]]; then
  work=$(mktemp -d)
  mkdir -p "$work"/{bin,proc,sys,dev,host,mods}
  cp /bin/busybox "$work/bin/busybox"
  order=()
  add_mod() {  # depth-first through modules.dep so dependencies load first
    local name=$1 path deps d
    path=$(awk -F: -v m="/$name.ko" '{ p = index($1, m) } p > 0 && p == length($1) - length(m) + 1 {print $1; exit}' "$MODDIR/modules.dep")
    [[ -n $path ]] || return 0   # built into the kernel
    for d in "${order[@]:-}"; do [[ $d == "$path" ]] && return 0; done
    deps=$(awk -F: -v p="$path" '$1 == p {print $2; exit}' "$MODDIR/modules.dep")
    for d in $deps; do add_mod "$(basename "$d" .ko)"; done
    order+=("$path")
  }
  for m in virtio_pci 9pnet_virtio 9p can can-raw vcan; do add_mod "$m"; done
  : > "$work/mods/order"
  for p in "${order[@]}"; do
    cp "$MODDIR/$p" "$work/mods/"; basename "$p" >> "$work/mods/order"
  done
  cat > "$work/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
echo "vm: kernel up ($(cut -d' ' -f1 /proc/uptime) s), loading can, can-raw, vcan and 9p"
for m in $(cat /mods/order); do insmod /mods/$m || echo "vm: insmod $m failed"; done
job=$(sed -n 's/.*rbfctl_job=\([^ ]*\).*/\1/p' /proc/cmdline)
if ! mount -t 9p -o trans=virtio,version=9p2000.L,msize=524288,cache=none hostroot /host; then
  echo "vm: cannot mount the host root over 9p"; poweroff -f
fi
for d in proc sys dev; do mount --bind /$d /host/$d; done
mount -t tmpfs tmpfs /host/dev/shm 2>/dev/null
mkdir -p /host/dev/shm/tmp
ip link set lo up
chroot /host /bin/sh -c "ip link add dev vcan0 type vcan && ip link set up vcan0" \
  || echo "vm: could not create vcan0"
echo "vm: host root mounted, vcan0 up ($(cut -d' ' -f1 /proc/uptime) s); running the command"
chroot /host /bin/bash "$job/cmd.sh"
echo $? > /host/$job/rc
sync
poweroff -f
INIT
  chmod +x "$work/init"
  (cd "$work" && find . | busybox cpio -o -H newc 2>/dev/null | gzip -1) > "$INITRD.tmp"
  mv "$INITRD.tmp" "$INITRD"
  rm -rf "$work"
fi

if [[ -n $PREPARE ]]; then
  echo "run-in-vm: kernel $KVER and its initramfs are ready in $VM" >&2
  exit 0
fi

# ---- the job ------------------------------------------------------------------------------
JOB=$(mktemp -d "$VM/job.XXXXXX")
trap 'rm -rf "$JOB"' EXIT
{
  echo ": > $(printf '%q' "$JOB/started")"
  echo "cd $(printf '%q' "$PWD") || exit 125"
  echo "export HOME=$(printf '%q' "${HOME:-/root}") PATH=$(printf '%q' "$PATH") RBFCTL_IN_VM=1"
  # 9p cannot truncate a file that is open but unlinked (pytest's capture does that), so
  # temporary files go to a tmpfs of the VM; /tmp itself is still this machine's.
  echo "export TMPDIR=/dev/shm/tmp"
  # tcg runs at about 1.5 % of real speed: host_sim's time limits on loading a file grow
  echo "export HOST_SIM_TIME_SCALE=\${HOST_SIM_TIME_SCALE:-100}"
  [[ -n ${CI:-} ]] && echo "export CI=$(printf '%q' "$CI")"
  printf '%q ' "$@"; echo
} > "$JOB/cmd.sh"
echo "run-in-vm: booting $KVER under qemu (tcg), then: $*" >&2
# The emulated kernel boots with quiet: while it has not reached the command, say so.
(t=0; while [[ ! -e $JOB/started ]]; do sleep 10; t=$((t + 10));
   [[ -e $JOB/started ]] || echo "run-in-vm: still booting ($t s)" >&2; done) &
ticker=$!
set +e
timeout --foreground -k 10 "$TIMEOUT" qemu-system-x86_64 -accel tcg -cpu max -m 2048 -smp 2 \
  -kernel "$VMLINUZ" -initrd "$INITRD" \
  -append "console=ttyS0 quiet loglevel=1 panic=-1 rbfctl_job=$JOB" \
  -virtfs "local,path=/,mount_tag=hostroot,security_model=passthrough,id=hostroot,multidevs=remap" \
  -display none -serial stdio -monitor none -no-reboot < /dev/null
qrc=$?
kill "$ticker" 2>/dev/null; wait "$ticker" 2>/dev/null
set -e
[[ $qrc -eq 124 ]] && { echo "run-in-vm: timed out after ${TIMEOUT}s" >&2; exit 124; }
[[ -f $JOB/rc ]] || die "the VM stopped without running the command (qemu exit $qrc)"
exit "$(cat "$JOB/rc")"
