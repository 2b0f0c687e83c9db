#!/usr/bin/env bash
# run-in-vm.sh [--timeout S] [--grace S] -- COMMAND [ARGS...]
# run-in-vm.sh --prepare      fetch the kernel and build the initramfs now, run nothing
#
# Runs COMMAND inside a Debian kernel booted under qemu (software emulation, -accel tcg) that
# has SocketCAN: the kernel's can, can-raw and vcan modules are loaded, vcan0 is created and
# up, and this machine's own root file system is mounted read-write over 9p and chrooted into,
# so COMMAND sees the same files, tools and .venv as here, in the current directory.
# Prints COMMAND's output as it comes (its stdout here on stdout, its stderr on stderr, over
# the 9p job folder; the kernel's console only if the command never started) and exits with
# its exit status (124 on time-out, 125 if the VM could not be set up or did not run it).
#
# Time-out: --timeout S, or HIL_TIMEOUT=S in the environment (make hil HIL_TIMEOUT=3600),
# limits the SILENCE: the VM is stopped when neither the boot nor the command has printed
# anything for S seconds (default 1800; 0: no limit). There is no wall-clock limit, since a
# run that keeps printing is progressing, however slowly the emulation goes.
# Signals: SIGINT, SIGTERM or SIGHUP here is passed into the VM to the command's process
# group (qemu runs in its own session, so a terminal's Ctrl-C does not kill it), which ends
# and writes its partial result; then this exits with the command's status (130 for Ctrl-C).
# If the command has not ended --grace S (RBFCTL_VM_GRACE, default 600) seconds after the
# signal, the VM is stopped and the exit is 128 + N. Before the command starts, a signal
# stops the VM at once.
#
# Inside, TMPDIR is a tmpfs of the VM (9p cannot truncate unlinked open files).
# Why: the kernel of these machines has no vcan ("ip link add dev vcan0 type vcan" fails).
# First use downloads the kernel package (apt-get download linux-image-*) into build/vm/;
# tools/setup.sh does it with --prepare, so that a machine offline after set-up can run it.
set -euo pipefail

TIMEOUT=${HIL_TIMEOUT:-1800}
GRACE=${RBFCTL_VM_GRACE:-600}
PREPARE=
while [[ $# -gt 0 ]]; do
  case "$1" in
    --timeout) TIMEOUT=$2; shift 2 ;;
    --grace) GRACE=$2; shift 2 ;;
    --prepare) PREPARE=1; shift ;;
    -h|--help) sed -n '2,29p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    *) break ;;
  esac
done
[[ $# -gt 0 || -n $PREPARE ]] || { echo "run-in-vm: no command given (see --help)" >&2; exit 125; }
[[ $TIMEOUT =~ ^[0-9]+$ && $GRACE =~ ^[0-9]+$ ]] \
  || { echo "run-in-vm: the time-out ($TIMEOUT) and grace ($GRACE) are whole seconds" >&2; exit 125; }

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
# The signals the host passes in: one line each (INT, TERM, HUP) in $job/signal, sent to the
# command's process group (its pid, which it writes to $job/pid, leads it: setsid).
( n=0
  while :; do
    if [ -f /host$job/signal ] && [ -s /host$job/pid ]; then
      m=$(wc -l < /host$job/signal); p=$(cat /host$job/pid)
      while [ "$n" -lt "$m" ]; do
        n=$((n + 1)); s=$(sed -n "${n}p" /host$job/signal)
        echo "vm: SIG$s to the command"; kill -"$s" -"$p"
      done
    fi
    sleep 1
  done ) &
watch=$!
# run in the foreground (an & command would start with SIGINT ignored, and keep it)
setsid chroot /host /bin/bash "$job/cmd.sh" > /host$job/out 2> /host$job/err
echo $? > /host$job/rc.tmp
kill $watch
sync
mv /host$job/rc.tmp /host$job/rc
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
qpid=
trap 'if [[ -n $qpid ]]; then kill -KILL "$qpid" 2>/dev/null || true; fi; rm -rf "$JOB"' EXIT
: > "$JOB/out"; : > "$JOB/err"; : > "$JOB/console"
{
  echo "echo \$\$ > $(printf '%q' "$JOB/pid")"
  echo ": > $(printf '%q' "$JOB/started")"
  echo "cd $(printf '%q' "$PWD") || exit 125"
  echo "export HOME=$(printf '%q' "${HOME:-/root}") PATH=$(printf '%q' "$PATH") RBFCTL_IN_VM=1"
  # 9p cannot truncate a file that is open but unlinked (pytest's capture does that), so
  # temporary files go to a tmpfs of the VM; /tmp itself is still this machine's.
  echo "export TMPDIR=/dev/shm/tmp"
  # tcg runs at about 1.5 % of real speed: host_sim's time limits on loading a file grow
  echo "export HOST_SIM_TIME_SCALE=\${HOST_SIM_TIME_SCALE:-100}"
  # its output goes to a file on 9p: Python would hold it back in a block buffer
  echo "export PYTHONUNBUFFERED=1"
  [[ -n ${CI:-} ]] && echo "export CI=$(printf '%q' "$CI")"
  printf '%q ' "$@"; echo
} > "$JOB/cmd.sh"
echo "run-in-vm: booting $KVER under qemu (tcg), then: $*" >&2
# qemu in its own session: a terminal's Ctrl-C reaches this script, which passes it on; and
# it dies with this script, however the script ends (setpriv --pdeathsig: SIGKILL too).
setsid setpriv --pdeathsig KILL qemu-system-x86_64 -accel tcg -cpu max -m 2048 -smp 2 \
  -kernel "$VMLINUZ" -initrd "$INITRD" \
  -append "console=ttyS0 quiet loglevel=1 panic=-1 rbfctl_job=$JOB" \
  -virtfs "local,path=/,mount_tag=hostroot,security_model=passthrough,id=hostroot,multidevs=remap" \
  -display none -serial "file:$JOB/console" -monitor none -no-reboot \
  < /dev/null > "$JOB/qemu.log" 2>&1 &
qpid=$!
# The command's output as it comes; of the console, the boot's own "vm:" lines (the kernel's,
# "reboot: Power down" among them, only if the command never started). Asynchronous
# commands of a script ignore SIGINT; these ignore TERM and HUP too, to show what follows.
( trap '' INT TERM HUP; exec tail -n +1 -s 0.2 -f --pid=$qpid "$JOB/out" ) &
t_out=$!
( trap '' INT TERM HUP; exec tail -n +1 -s 0.2 -f --pid=$qpid "$JOB/err" >&2 ) &
t_err=$!
( trap '' INT TERM HUP; tail -n +1 -s 0.2 -f --pid=$qpid "$JOB/console" \
    | grep --line-buffered -a '^vm: ' >&2 ) &
t_con=$!
sig=; sig_at=; timed_out=; grace_out=; forced=
forward() {  # a signal here: into the VM once the command runs, else stop the VM now
  if [[ -n $sig ]]; then  # a second one: the user wants it stopped now
    echo "run-in-vm: SIG$1 again: stopping the VM now" >&2
    forced=1; kill -KILL "$qpid" 2>/dev/null || true; return
  fi
  sig=$1; sig_at=$SECONDS
  if [[ -e $JOB/started ]]; then
    echo "run-in-vm: SIG$1: passing it to the command in the VM (it has ${GRACE}s to end)" >&2
    echo "$1" >> "$JOB/signal"
  else
    echo "run-in-vm: SIG$1 before the command started: stopping the VM" >&2
    kill -KILL "$qpid" 2>/dev/null || true
  fi
}
trap 'forward INT' INT
trap 'forward TERM' TERM
trap 'forward HUP' HUP
size() { local t=0 f; for f in "$JOB/out" "$JOB/err" "$JOB/console"; do
  t=$((t + $(stat -c %s "$f" 2>/dev/null || echo 0))); done; echo "$t"; }
last=$(size); quiet_since=$SECONDS; tick=30
while kill -0 "$qpid" 2>/dev/null; do
  sleep 1 & wait $! 2>/dev/null || true
  now=$(size)
  if [[ $now != "$last" ]]; then last=$now; quiet_since=$SECONDS; fi
  if [[ ! -e $JOB/started && $SECONDS -ge $tick ]]; then
    echo "run-in-vm: still booting ($SECONDS s)" >&2; tick=$((tick + 30))
  fi
  if [[ $TIMEOUT -gt 0 && $((SECONDS - quiet_since)) -ge $TIMEOUT ]]; then
    timed_out=1; kill -KILL "$qpid" 2>/dev/null || true; break
  fi
  if [[ -n $sig_at && $((SECONDS - sig_at)) -ge $GRACE ]]; then
    grace_out=1; kill -KILL "$qpid" 2>/dev/null || true; break
  fi
done
set +e
{ wait "$qpid"; } 2>/dev/null; qrc=$?  # (no "Killed" line: ours is said below)
wait "$t_out" "$t_err" "$t_con" 2>/dev/null
set -e
trap - INT TERM HUP
if [[ -n $timed_out ]]; then
  echo "run-in-vm: no output for ${TIMEOUT}s (HIL_TIMEOUT): the VM was stopped" >&2; exit 124
fi
if [[ -f $JOB/rc ]]; then exit "$(cat "$JOB/rc")"; fi
code=125
if [[ -n $sig ]]; then code=$((128 + $(kill -l "$sig"))); fi
if [[ -n $forced ]]; then
  echo "run-in-vm: stopped at the second signal, before the command ended" >&2
elif [[ -n $grace_out ]]; then
  echo "run-in-vm: the command had not ended ${GRACE}s after SIG$sig: the VM was stopped" >&2
elif [[ ! -e $JOB/started ]]; then
  [[ -n $sig ]] || { echo "run-in-vm: the console's last lines:" >&2; tail -n 30 "$JOB/console" >&2; }
  echo "run-in-vm: the VM stopped without running the command (qemu exit $qrc)" >&2
else
  echo "run-in-vm: the VM stopped before the command ended (qemu exit $qrc)" >&2
fi
exit "$code"
