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
#   vm_run.sh --work DIR [--bin FILE]... [--file SRC:DEST]... [--timeout S] -- 'shell command'
set -euo pipefail

work=""
bins=()
files=()
timeout_s=300
mem_mb=1536
while [ $# -gt 0 ]; do
  case $1 in
    --work) work=$2; shift 2 ;;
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

for tool in qemu-system-x86_64 busybox cpio modinfo apt-get dpkg-deb; do
  if ! command -v "$tool" >/dev/null && [ ! -x "/usr/sbin/$tool" ] && [ ! -x "/sbin/$tool" ]; then
    echo "vm_run: $tool is missing (bash tools/install-deps.sh installs it)" >&2
    exit 125
  fi
done
PATH=$PATH:/usr/sbin:/sbin

# --- The kernel: Debian's, unpacked once into the work folder and reused. ---
kroot=$work/kernel
if [ ! -f "$kroot/.complete" ]; then
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
  if [ -z "$pkg" ]; then
    apt-get update -qq >&2 || true
    pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
  fi
  [ -n "$pkg" ] || { echo "vm_run: apt knows no linux-image-amd64" >&2; exit 125; }
  rm -rf "$kroot" "$work/deb"
  mkdir -p "$kroot" "$work/deb"
  echo "vm_run: fetching $pkg (Debian's kernel) into $work/deb" >&2
  (cd "$work/deb" && apt-get download -q "$pkg" >&2 2>/dev/null) ||
    (apt-get update -qq >&2 && cd "$work/deb" && apt-get download -q "$pkg" >&2)
  # Only the kernel image and the media drivers are needed: unpacking all 400 MB takes longer.
  dpkg-deb --fsys-tarfile "$work"/deb/*.deb |
    tar -x -C "$kroot" --wildcards './boot/vmlinuz-*' './lib/modules/*/kernel/drivers/media/*'
  rm -rf "$work/deb"
  touch "$kroot/.complete"
fi
vmlinuz=$(ls "$kroot"/boot/vmlinuz-* | head -1)
moddir=$(ls -d "$kroot"/lib/modules/* | head -1)

# Modules in load order: each one's dependencies (modinfo's "depends") before itself.
declare -A seen=()
ordered=()
add_module() {
  local name=${1//-/_} f dep
  [ -n "${seen[$name]:-}" ] && return 0
  seen[$name]=1
  f=$(find "$moddir" -name "$name.ko" -o -name "${name//_/-}.ko" | head -1)
  [ -n "$f" ] || { echo "vm_run: module $name not found in $moddir" >&2; exit 125; }
  for dep in $(modinfo -F depends "$f" | tr ',' ' '); do add_module "$dep"; done
  ordered+=("$f")
}
add_module vivid

# --- The initramfs. ---
rootfs=$work/rootfs
rm -rf "$rootfs"
mkdir -p "$rootfs"/{bin,sbin,dev,proc,sys,tmp,modules,opt/bin,lib64,etc}
cp "$(command -v busybox)" "$rootfs/bin/busybox"
for applet in $("$rootfs/bin/busybox" --list); do
  [ "$applet" = busybox ] || ln -sf busybox "$rootfs/bin/$applet"
done
i=0
for f in "${ordered[@]}"; do
  cp "$f" "$rootfs/modules/$(printf %02d $i)-$(basename "$f")"
  i=$((i + 1))
done
copy_with_libs() {
  local src=$1 dest=$2 lib
  cp "$src" "$rootfs$dest"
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
(cd "$rootfs" && find . | cpio -o -H newc --quiet | gzip -1) >"$work/initrd.cpio.gz"

# --- Boot. The console is the only channel back. ---
log=$work/console.log
start=$(date +%s)
set +e
timeout --foreground "$timeout_s" qemu-system-x86_64 -accel tcg -cpu max -smp 1 -m "$mem_mb" \
  -nographic -no-reboot -kernel "$vmlinuz" -initrd "$work/initrd.cpio.gz" \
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
