#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the libFuzzer targets of fuzz/ (clang-14, ASan + UBSan) into build-fuzz/ and runs each
# for a bounded time, one after the other.
#   tools/fuzz.sh [TARGET...]     e.g. tools/fuzz.sh preset lcm_decode; default: every target
#   tools/fuzz.sh --seeds         no fuzzing: brings an existing fuzz build up to date and runs
#                                 every target over its seeds only (ctest -L fuzz there, seconds);
#                                 exit 77 (skipped) when there is no fuzz build. ctest's
#                                 fuzz_seed_corpora test in the main build runs this.
#   FUZZ_SECONDS=60               seconds per target (the default)
#   FUZZ_RUNS=1000000             instead: this many inputs per target
#   FUZZ_TIMEOUT=10               an input running longer than this many seconds is a finding
#   EDGETRACK_FUZZ_BUILD_DIR      the build folder (default build-fuzz/)
# Each target starts from its seeds (the repository's files, fuzz/make_seeds.cpp) and from what
# earlier runs kept in BUILD/fuzz/work/TARGET/ (not committed; delete it to start afresh). A crash,
# a sanitizer report, a leak, a failed property check (fuzz/fuzz_check.h) or a timeout leaves the
# input in BUILD/fuzz/crashes/TARGET/ (crash-*, leak-*, timeout-*) with the log beside it, and
# makes the script exit 1 after the other targets have run. Reproduce one with
#   BUILD/fuzz/fuzz_TARGET BUILD/fuzz/crashes/TARGET/crash-...
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_FUZZ_BUILD_DIR:-$root/build-fuzz}
seconds=${FUZZ_SECONDS:-60}
runs=${FUZZ_RUNS:-}
timeout_s=${FUZZ_TIMEOUT:-10}
if [ "${1:-}" = --seeds ]; then
  if [ ! -f "$build/build.ninja" ]; then
    echo "fuzz.sh: no fuzz build in $build (tools/fuzz.sh makes one): skipped" >&2
    exit 77
  fi
  cmake --build "$build" -j"$(nproc)" --target fuzz_all
  exec ctest --test-dir "$build" -L '^fuzz$' --output-on-failure
fi
all=(daemon_config tag_layout camera_file mjpeg lcm_decode udpm preset fuser_config
  tracker_checkerboard tracker_apriltag)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")

bash "$root/tools/install-deps.sh"
# clang-14 and its runtimes (libFuzzer, the sanitizers): only this script needs them.
missing=()
for p in clang-14 libclang-rt-14-dev ccache; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "fuzz.sh: installing ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
    -DEDGETRACK_FUZZ=ON -DEDGETRACK_BUILD_TESTS=OFF -DEDGETRACK_BUILD_BENCHMARKS=OFF >/dev/null
fi
build_targets=(fuzz_make_seeds)
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
cmake --build "$build" -j"$(nproc)" --target "${build_targets[@]}"

corpus=$build/fuzz/corpus
"$build/fuzz/fuzz_make_seeds" "$root" "$corpus"

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ -n "$runs" ]; then bound=(-runs="$runs"); else bound=(-max_total_time="$seconds"); fi
failed=()
summary=()
for t in "${targets[@]}"; do
  work=$build/fuzz/work/$t
  crashes=$build/fuzz/crashes/$t
  mkdir -p "$work" "$crashes"
  log=$crashes/fuzz.log
  echo "fuzz.sh: $t (${bound[*]})" >&2
  rc=0
  "$build/fuzz/fuzz_$t" "${bound[@]}" -timeout="$timeout_s" -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$crashes/" "$work" "$corpus/$t" >"$log" 2>&1 || rc=$?
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  summary+=("$(printf '%-22s %10s inputs  rc %s' "$t" "${executed:-?}" "$rc")")
  if [ "$rc" -ne 0 ]; then
    failed+=("$t")
    echo "fuzz.sh: $t FAILED (rc $rc); the input is in $crashes/, the log is $log:" >&2
    grep -m 5 -E 'ERROR|runtime error|fuzz check failed|Test unit written' "$log" >&2 || true
  fi
done
printf '%s\n' "${summary[@]}" >&2
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: findings in ${failed[*]}" >&2
  exit 1
fi
