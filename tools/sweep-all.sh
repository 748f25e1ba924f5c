#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Every full test-bed preset, clean and realistic, with its target check and plots: the runs
# docs/ACCURACY.md reports, from one command (about an hour on two cores).
#   bash tools/sweep-all.sh [OUT_DIR] [PRESET ...]   (default: sweeps/, every built-in preset)
# Each run writes OUT_DIR/PRESET-PROFILE/ and its log; the calibration preset goes through
# `edgetrack calibrate`. Ends with one line per run, met or MISSED, and exits 1 if any missed.
# repeat misses under the realistic profile by design: its target is a spread of 0 between the
# 30 estimates, and the realistic noise differs from frame to frame.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
out=${1:-sweeps}
shift $(($# > 0 ? 1 : 0))
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(repeat distance distance-far rotation rotation-wide
  calibration tag-distance tag-rotation cube-turn tag-false)
bash "$root/tools/build.sh" || exit 1
edgetrack="$build/apps/edgetrack"
mkdir -p "$out"
summary=()
missed=0
for preset in "${presets[@]}"; do
  for profile in clean realistic; do
    dir="$out/$preset-$profile"
    log="$dir.log"
    start=$SECONDS
    if [ "$preset" = calibration ]; then
      mkdir -p "$dir"
      "$edgetrack" calibrate --preset calibration --profile "$profile" --out "$dir/camera.yaml" \
        --check >"$log" 2>&1
    else
      "$edgetrack" sweep --preset "$preset" --profile "$profile" --out "$dir" --check --plot \
        --plot-script "$root/tools/plot_sweep.py" >"$log" 2>&1
    fi
    rc=$?
    if [ "$rc" -eq 0 ]; then verdict="met   "; else
      verdict="MISSED"
      missed=1
    fi
    line=$(printf '%s %-12s %-9s %5d s  %s' "$verdict" "$preset" "$profile" $((SECONDS - start)) "$log")
    echo "$line"
    summary+=("$line")
  done
done
echo
printf '%s\n' "${summary[@]}"
exit "$missed"
