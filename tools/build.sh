#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs what is missing and builds edgetrack into build/ (or $EDGETRACK_BUILD_DIR).
#   tools/build.sh [-DVAR=VALUE...] [-- TARGET...]
# A build folder without build.ninja is configured first (RelWithDebInfo unless a -D option says
# otherwise); an existing one is reconfigured only when -D options are given, so its build type and
# the options it was given before stay. Without TARGETs everything is built.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
options=()
targets=()
while [ $# -gt 0 ]; do
  if [ "$1" = -- ]; then
    shift
    targets=("$@")
    break
  fi
  options+=("$1")
  shift
done
bash "$root/tools/install-deps.sh"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${options[@]}" >/dev/null
elif [ ${#options[@]} -gt 0 ]; then
  cmake -S "$root" -B "$build" "${options[@]}" >/dev/null
fi
if [ ${#targets[@]} -gt 0 ]; then
  cmake --build "$build" -j"$(nproc)" --target "${targets[@]}"
else
  cmake --build "$build" -j"$(nproc)"
fi
