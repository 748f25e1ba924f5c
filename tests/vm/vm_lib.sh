# SPDX-License-Identifier: Apache-2.0
# What both VM harnesses (vm_run.sh: vivid in a busybox VM; systemd_vm_run.sh: systemd as PID 1)
# share: the host tools they need, Debian's kernel fetched once, modules in load order, and a
# busybox initramfs. Sourced; every function reports as "$vm_tag: ..." and exits 125 (the VM
# could not be made) on failure.

# vm_require_tools TOOL...: each must be on PATH (or in /sbin, /usr/sbin).
vm_require_tools() {
  local tool
  for tool in "$@"; do
    if ! command -v "$tool" >/dev/null && [ ! -x "/usr/sbin/$tool" ] && [ ! -x "/sbin/$tool" ]; then
      echo "$vm_tag: $tool is missing (bash tools/install-deps.sh installs it)" >&2
      exit 125
    fi
  done
}

# vm_fetch_kernel KROOT PATTERN...: unpacks the files of Debian's linux-image-amd64 that match the
# tar PATTERNs into KROOT, once (apt-get download, never installed on the host; unpacking only
# what is needed, since the whole package is 400 MB). Sets vmlinuz and moddir.
vm_fetch_kernel() {
  local kroot=$1 pkg deb
  shift
  if [ ! -f "$kroot/.complete" ]; then
    pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
    if [ -z "$pkg" ]; then
      apt-get update -qq >&2 || true
      pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
    fi
    [ -n "$pkg" ] || { echo "$vm_tag: apt knows no linux-image-amd64" >&2; exit 125; }
    deb=$kroot.deb
    rm -rf "$kroot" "$deb"
    mkdir -p "$kroot" "$deb"
    echo "$vm_tag: fetching $pkg (Debian's kernel) into $deb" >&2
    (cd "$deb" && apt-get download -q "$pkg" >&2 2>/dev/null) ||
      (apt-get update -qq >&2 && cd "$deb" && apt-get download -q "$pkg" >&2)
    dpkg-deb --fsys-tarfile "$deb"/*.deb | tar -x -C "$kroot" --wildcards './boot/vmlinuz-*' "$@"
    rm -rf "$deb"
    touch "$kroot/.complete"
  fi
  vmlinuz=$(ls "$kroot"/boot/vmlinuz-* | head -1)
  moddir=$(ls -d "$kroot"/lib/modules/* | head -1)
}

# vm_add_module NAME: appends NAME's .ko to vm_modules, after its dependencies (modinfo's
# "depends"), each once. Needs moddir.
declare -A vm_module_seen=()
vm_modules=()
vm_add_module() {
  local name=${1//-/_} f dep
  [ -n "${vm_module_seen[$name]:-}" ] && return 0
  vm_module_seen[$name]=1
  f=$(find "$moddir" \( -name "$name.ko" -o -name "${name//_/-}.ko" \) | head -1)
  [ -n "$f" ] || { echo "$vm_tag: module $name not found in $moddir" >&2; exit 125; }
  for dep in $(modinfo -F depends "$f" | tr ',' ' '); do vm_add_module "$dep"; done
  vm_modules+=("$f")
}

# vm_busybox_root ROOTFS: busybox and its applets in ROOTFS/bin, and vm_modules numbered in load
# order in ROOTFS/modules (the init loads /modules/*.ko in glob order).
vm_busybox_root() {
  local rootfs=$1 applet f i=0
  mkdir -p "$rootfs"/{bin,dev,proc,sys,modules}
  cp "$(command -v busybox)" "$rootfs/bin/busybox"
  for applet in $("$rootfs/bin/busybox" --list); do
    [ "$applet" = busybox ] || ln -sf busybox "$rootfs/bin/$applet"
  done
  for f in "${vm_modules[@]}"; do
    cp "$f" "$rootfs/modules/$(printf %02d $i)-$(basename "$f")"
    i=$((i + 1))
  done
}
