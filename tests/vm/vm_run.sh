#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Boots Debian's own kernel under qemu (TCG) with the vivid driver loaded and runs one command.
#
# The VM is assembled from Debian packages only: linux-image-amd64 (fetched with apt-get download
# and unpacked into the work folder, never installed on the host), busybox-static for the init,
# and the programs named with --bin plus the shared libraries ldd says they need. The command's
# output comes back on the serial console; its exit status comes back as the line
# "VM-EXIT <rc>", and this script exits with that status (125 when the VM itself failed).
#
#   vm_run.sh --work DIR [--name NAME] [--bin FILE]... [--file SRC:DEST]... [--timeout S]
#             [--mem MB] -- 'shell command'
# --name keeps the initramfs and console.log in DIR/NAME (the kernel stays in DIR/kernel), so that
# differently named runs can share DIR.
set -euo pipefail

work=""
name=""
bins=()
files=()
timeout_s=300
mem_mb=1536
while [ $# -gt 0 ]; do
  case $1 in
    --work) work=$2; shift 2 ;;
    --name) name=$2; shift 2 ;;
    --bin) bins+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --mem) mem_mb=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "vm_run: unknown argument $1" >&2; exit 2 ;;
  esac
done
cmd=${1:?vm_run: a command to run inside the VM is required}
[ -n "$work" ] || { echo "vm_run: --work DIR is required" >&2; exit 2; }
mkdir -p "$work"
work=$(cd "$work" && pwd)

vm_tag=vm_run
source "$(dirname "$0")/vm_lib.sh"
vm_require_tools qemu-system-x86_64 busybox cpio modinfo apt-get dpkg-deb
PATH=$PATH:/usr/sbin:/sbin

# --- The kernel: Debian's, unpacked once into the work folder and reused (the image and the
# media drivers only). ---
vm_fetch_kernel "$work/kernel" './lib/modules/*/kernel/drivers/media/*'
vm_add_module vivid

# --- The initramfs. ---
run=$work${name:+/$name}
mkdir -p "$run"
rootfs=$run/rootfs
rm -rf "$rootfs"
mkdir -p "$rootfs"/{sbin,tmp,opt/bin,lib64,etc}
vm_busybox_root "$rootfs"
copy_with_libs() {
  local src=$1 dest=$2 lib
  # Without their debug info (RelWithDebInfo programs are mostly that): a smaller initramfs packs
  # and boots faster.
  strip --strip-debug -o "$rootfs$dest" "$src" 2>/dev/null || cp "$src" "$rootfs$dest"
  for lib in $(ldd "$src" | awk '/=> \// {print $3} /^\t\/lib/ {print $1}'); do
    [ -e "$rootfs$lib" ] && continue
    mkdir -p "$rootfs$(dirname "$lib")"
    cp -L "$lib" "$rootfs$lib"
  done
}
for b in "${bins[@]}"; do copy_with_libs "$b" "/opt/bin/$(basename "$b")"; done
for f in "${files[@]}"; do
  mkdir -p "$rootfs$(dirname "${f#*:}")"
  cp -r "${f%%:*}" "$rootfs${f#*:}"
done
printf '%s\n' "$cmd" >"$rootfs/opt/command.sh"
cat >"$rootfs/init" <<'INIT'
#!/bin/busybox sh
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
for m in /modules/*.ko; do
  case $m in
    # One instance: a capture node and an output node (for loop-video). Inputs: webcam, TV,
    # S-Video, HDMI (the default); outputs: S-Video, HDMI.
    *vivid.ko) insmod "$m" n_devs=1 node_types=0x101 || echo "insmod $m failed" ;;
    *) insmod "$m" || echo "insmod $m failed" ;;
  esac
done
export PATH=/opt/bin:/bin LD_LIBRARY_PATH=/opt/lib
cd /tmp
sh /opt/command.sh
echo "VM-EXIT $?"
poweroff -f
INIT
chmod +x "$rootfs/init"
(cd "$rootfs" && find . | cpio -o -H newc --quiet | gzip -1) >"$run/initrd.cpio.gz"

# --- Boot. The console is the only channel back. ---
log=$run/console.log
start=$(date +%s)
set +e
timeout --foreground "$timeout_s" qemu-system-x86_64 -accel tcg -cpu max -smp 1 -m "$mem_mb" \
  -nographic -no-reboot -kernel "$vmlinuz" -initrd "$run/initrd.cpio.gz" \
  -append "console=ttyS0 quiet loglevel=4 panic=-1" -net none </dev/null | tee "$log"
qrc=${PIPESTATUS[0]}
set -e
echo "vm_run: VM ran $(( $(date +%s) - start )) s (qemu exit $qrc)" >&2
rc=$(tr -d '\r' <"$log" | awk '/^VM-EXIT [0-9]+$/ {print $2}' | tail -1)
if [ -z "$rc" ]; then
  echo "vm_run: the VM did not report an exit status (qemu exit $qrc; timeout $timeout_s s)" >&2
  exit 125
fi
exit "$rc"
