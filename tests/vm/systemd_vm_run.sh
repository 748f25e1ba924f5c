#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Boots Debian's kernel under qemu (TCG) with this machine's own root file system as the VM's root
# and a real systemd as PID 1, and runs one script there as a systemd service.
#
# The root is this machine's "/" shared read-only over virtio-9p, with a tmpfs overlay on top so
# the VM can write (dpkg -i, /etc, the journal) without touching the host. A busybox initramfs
# loads the 9p and overlay modules (Debian builds them as modules), mounts the overlay and
# switch_roots into /lib/systemd/systemd, which boots to edgetrack-vmtest.target: sysinit,
# basic, and one service that runs the script with its output on the serial console. The script's
# exit status comes back as the line "VM-EXIT <rc>"; this script exits with it (125 when the VM
# itself failed). Nothing is fetched but the kernel package (apt-get download, Debian's mirror).
#
#   systemd_vm_run.sh --work DIR [--timeout S] [--mem MB] [--smp N] -- SCRIPT [ARG...]
# SCRIPT and its arguments are paths on this machine: the VM sees them at the same paths, except
# under /tmp and /mnt, which are the VM's own (keep SCRIPT, its files and DIR elsewhere).
set -euo pipefail

work=""
timeout_s=400
mem_mb=2048
smp=2
while [ $# -gt 0 ]; do
  case $1 in
    --work) work=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --mem) mem_mb=$2; shift 2 ;;
    --smp) smp=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "systemd_vm_run: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ $# -ge 1 ] || { echo "systemd_vm_run: a script to run inside the VM is required" >&2; exit 2; }
[ -n "$work" ] || { echo "systemd_vm_run: --work DIR is required" >&2; exit 2; }
script=$(realpath "$1")
shift
mkdir -p "$work"
work=$(cd "$work" && pwd)
PATH=$PATH:/usr/sbin:/sbin

vm_tag=systemd_vm_run
source "$(dirname "$0")/vm_lib.sh"
vm_require_tools qemu-system-x86_64 busybox cpio modinfo apt-get dpkg-deb
[ -x /lib/systemd/systemd ] || { echo "systemd_vm_run: no /lib/systemd/systemd here" >&2; exit 125; }
if ! qemu-system-x86_64 -help | grep -q -- '^-virtfs'; then
  echo "systemd_vm_run: this qemu has no virtfs (virtio-9p)" >&2
  exit 125
fi

# --- The kernel: Debian's, unpacked once (image + the modules this VM needs) and reused. ---
vm_fetch_kernel "$work/kernel" './lib/modules/*/kernel/fs/*' './lib/modules/*/kernel/net/9p/*' \
  './lib/modules/*/kernel/drivers/virtio/*' './lib/modules/*/kernel/lib/*'

# autofs4 and binfmt_misc: systemd mounts binfmt_misc on an automount at boot; the modules are
# not in the root file system (the host runs another kernel), so they come from here.
for m in virtio_pci 9pnet_virtio 9p overlay autofs4 binfmt_misc; do vm_add_module "$m"; done

# --- The initramfs: modules, busybox, the units that make the VM's boot target. ---
rootfs=$work/initramfs
rm -rf "$rootfs"
mkdir -p "$rootfs"/guest/etc/systemd/system
vm_busybox_root "$rootfs"

# The boot target: what sysinit and basic bring (journald, udev, tmpfiles, the cgroup tree) and
# the test service; no getty, no network, no display manager.
cat >"$rootfs/guest/etc/systemd/system/edgetrack-vmtest.target" <<'UNIT'
[Unit]
Description=edgetrack VM test
Requires=basic.target edgetrack-vmtest.service
After=basic.target
AllowIsolate=yes
UNIT
args=""
for a in "$@"; do args="$args $(printf '%q' "$(realpath -m "$a" 2>/dev/null || echo "$a")")"; done
cat >"$rootfs/guest/etc/systemd/system/edgetrack-vmtest.service" <<UNIT
[Unit]
Description=edgetrack VM test script
After=basic.target

[Service]
Type=simple
ExecStart=/bin/bash -c 'bash $script$args; echo "VM-EXIT \$\$?"; systemctl poweroff --force --force'
StandardOutput=tty
StandardError=inherit
TTYPath=/dev/ttyS0
Environment=EDGETRACK_VM=1 HOME=/root SYSTEMD_PAGER=cat SYSTEMD_COLORS=0
UNIT
printf 'edgetrack-vm\n' >"$rootfs/guest/etc/hostname"

cat >"$rootfs/init" <<'INIT'
#!/bin/busybox sh
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
echo "initramfs: $(cut -d' ' -f1 /proc/uptime) s: loading 9p and overlay"
for m in /modules/*.ko; do insmod "$m" || echo "insmod $m failed"; done
mkdir -p /lower /rw /newroot
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=262144,cache=loose hostroot /lower ||
  { echo "initramfs: cannot mount the 9p share"; echo "VM-EXIT 125"; poweroff -f; }
mount -t tmpfs -o mode=755 rw /rw
mkdir -p /rw/upper /rw/work
mount -t overlay -o lowerdir=/lower,upperdir=/rw/upper,workdir=/rw/work overlay /newroot ||
  { echo "initramfs: overlay mount failed"; echo "VM-EXIT 125"; poweroff -f; }
cp -a /guest/. /newroot/
# Nothing of the host's /mnt (the host's own tooling) is the VM's business. /tmp is the VM's own
# (systemd-tmpfiles empties /tmp at boot: on the overlay that would mean a whiteout for every file
# in the host's /tmp, minutes under TCG). The host root may come from a container image: its
# /.dockerenv would make systemd believe it runs in a container (no udev, no kernel command line).
mount -t tmpfs -o mode=755 mnt /newroot/mnt
mount -t tmpfs -o mode=1777 tmp /newroot/tmp
rm -f /newroot/.dockerenv /newroot/run/.containerenv
mount --move /dev /newroot/dev
umount /proc /sys
echo "initramfs: $(cut -d' ' -f1 /newroot/dev/../proc/uptime 2>/dev/null) switching to systemd"
exec switch_root /newroot /lib/systemd/systemd --unit=edgetrack-vmtest.target
INIT
chmod +x "$rootfs/init"
(cd "$rootfs" && find . | cpio -o -H newc --quiet | gzip -1) >"$work/initrd.cpio.gz"

# --- Boot. The console is the only channel back. ---
log=$work/console.log
start=$(date +%s.%N)
set +e
timeout --foreground "$timeout_s" qemu-system-x86_64 -accel tcg -cpu max -smp "$smp" \
  -m "$mem_mb" -nographic -no-reboot -kernel "$vmlinuz" -initrd "$work/initrd.cpio.gz" \
  -append "console=ttyS0 quiet loglevel=4 panic=-1 systemd.unit=edgetrack-vmtest.target systemd.show_status=error" \
  -net none \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  </dev/null | tee "$log"
qrc=${PIPESTATUS[0]}
set -e
echo "systemd_vm_run: VM ran $(python3 -c "import time; print(f'{time.time() - $start:.1f}')") s (qemu exit $qrc)" >&2
rc=$(tr -d '\r' <"$log" | awk '/^VM-EXIT [0-9]+$/ {print $2}' | tail -1)
if [ -z "$rc" ]; then
  echo "systemd_vm_run: the VM did not report an exit status (qemu exit $qrc; timeout $timeout_s s)" >&2
  exit 125
fi
exit "$rc"
