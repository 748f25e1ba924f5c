#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest's entry to the unit under a real systemd: builds the .deb with CPack, boots the systemd VM
# (systemd_vm_run.sh: this machine's root over 9p + a tmpfs overlay, systemd as PID 1) and runs
# systemd_vm_guest.sh there (install, start, watchdog restart, reload, refused reload, stop).
#
#   systemd_vm_test.sh BUILD_DIR
# VM_WORK (default BUILD_DIR/systemd-vm; never under /tmp, which the VM does not see) keeps the
# unpacked kernel between runs. A deb given as DEB= is used instead of building one.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
build=$(cd "${1:?usage: systemd_vm_test.sh BUILD_DIR}" && pwd)
work=${VM_WORK:-$build/systemd-vm}
case $work in /tmp/*) echo "systemd vm test: VM_WORK must not be under /tmp (the VM has its own)"; exit 2 ;; esac
mkdir -p "$work"
start=$(date +%s)

deb=${DEB:-}
if [ -z "$deb" ]; then
  rm -rf "$work/cpack"
  if ! (cd "$build" && cpack -G DEB -B "$work/cpack") >"$work/cpack.log" 2>&1; then
    tail -15 "$work/cpack.log"
    echo "0 passed, 1 failed"
    exit 1
  fi
  deb=$(ls "$work"/cpack/edgetrack_*.deb | head -1)
  echo "systemd vm test: built $(basename "$deb") in $(( $(date +%s) - start )) s"
fi

bash "$here/systemd_vm_run.sh" --work "$work" --timeout 540 -- \
  "$here/systemd_vm_guest.sh" "$deb" "$src"
rc=$?
log=$work/console.log
summary=$(tr -d '\r' <"$log" 2>/dev/null | grep -E '^[0-9]+ passed, [0-9]+ failed$' | tail -1)
passed=${summary%% passed*}
failed=$(echo "$summary" | sed -n 's/.* \([0-9]*\) failed$/\1/p')
passed=${passed:-0}
failed=${failed:-0}
echo "systemd vm test: $(( $(date +%s) - start )) s in all, VM exit status $rc"
if [ "$rc" -eq 125 ]; then
  echo "systemd vm test: the VM could not be built or booted (see above)"
  failed=$((failed + 1))
elif [ "$rc" -ne 0 ] && [ "$failed" -eq 0 ]; then
  failed=1  # the guest script died without its closing line
fi
echo "$passed passed, $failed failed"
[ "$rc" -eq 0 ] && [ "$failed" -eq 0 ]
