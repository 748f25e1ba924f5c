#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds edgetrack under the sanitizers and runs its tests there:
#   build-asan/  -DEDGETRACK_SANITIZE=ON  AddressSanitizer + UndefinedBehaviorSanitizer (and leaks)
#   build-tsan/  -DEDGETRACK_TSAN=ON      ThreadSanitizer
#   tools/sanitize.sh [asan] [tsan]       default: both, ASan first
#   SANITIZE_SCOPE=all (default)   every test but the vm label (qemu): unit tests and the
#                                  whole-program ones (e2e: daemon, monitor, fuser, python, sweeps)
#   SANITIZE_SCOPE=unit            ctest -LE 'e2e|vm': the GoogleTest cases and the small CLI tests
#   SANITIZE_SCOPE=threads         only what runs threads, and only their binaries are built:
#       BackgroundSearchTest, CpuBudgetTest      tracker/background_search (the search worker)
#       BoundedSearchTest, CheckerboardTracking  the checkerboard search worker (searchBudgetMs)
#       AprilTagBackgroundTest, AprilTagSharing  the AprilTag worker (AprilTagOptions::background)
#       Pipeline*                                the frame loop with both workers
#       FusedTargetClientTest                    the fuser client's seqlock (reader and writer)
#       LoggingTest                              edgetrackd's log thread
#       apps_daemon_lcm_test, fuser_lcm_test     edgetrackd and edgetrack-fuser, whole programs
#   SANITIZE_TARGETS="A B"         build only these targets (then name the tests: -- -R ...)
#   Extra arguments after -- go to ctest (e.g. -- -R Pipeline).
# Left out everywhere: the tests that count heap allocations (names with "Allocat"): they replace
# malloc (common/alloc_counter.h), which cannot coexist with a sanitizer's; in these builds the
# counter replaces nothing and says -1. ThreadSanitizer's suppressions: tools/tsan.supp.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scope=${SANITIZE_SCOPE:-all}
kinds=()
ctest_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    asan | tsan) kinds+=("$1") ;;
    --)
      shift
      ctest_args=("$@")
      break
      ;;
    *)
      echo "usage: tools/sanitize.sh [asan] [tsan] [-- CTEST_ARGS...]" >&2
      exit 2
      ;;
  esac
  shift
done
[ ${#kinds[@]} -gt 0 ] || kinds=(asan tsan)
bash "$root/tools/install-deps.sh"

exclude='[Aa]llocat'
case "$scope" in
  all) select=(-LE '^vm$' -E "$exclude") targets=() ;;
  unit) select=(-LE '^(e2e|vm)$' -E "$exclude") targets=() ;;
  threads)
    select=(-E "$exclude" -R '^((BackgroundSearch|CpuBudget|BoundedSearch|CheckerboardTracking|AprilTagBackground|AprilTagSharing|Pipeline[A-Za-z]*|FusedTargetClient|Logging)Test\.|apps_daemon_lcm_test$|fuser_lcm_test$)')
    targets=(tracker_background_search_test tracker_checkerboard_tracker_test tracker_apriltag_test
      pipeline_test fuser_client_test deploy_logging_test edgetrackd edgetrack edgetrack-fuser)
    ;;
  *)
    echo "sanitize.sh: SANITIZE_SCOPE must be all, unit or threads" >&2
    exit 2
    ;;
esac

[ -z "${SANITIZE_TARGETS:-}" ] || read -r -a targets <<<"$SANITIZE_TARGETS"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
rc=0
for kind in "${kinds[@]}"; do
  build=$root/build-$kind
  if [ "$kind" = asan ]; then
    option=-DEDGETRACK_SANITIZE=ON
    # Leaks are findings; a UB report stops the program (-fno-sanitize-recover) with its stack.
    # Mesa's software driver, which the synthetic camera's renderer loads, keeps a few blocks
    # reachable only from its own statics and is unloaded (eglTerminate) before LeakSanitizer
    # looks at exit: 240 bytes reported as leaked from an "<unknown module>", which no
    # suppression can name. Preloaded, the driver stays mapped and nothing is reported.
    dri=/usr/lib/$(gcc -print-multiarch)/dri/swrast_dri.so
    if [ -f "$dri" ]; then
      export LD_PRELOAD="$dri${LD_PRELOAD:+ $LD_PRELOAD}"
      asan_order=verify_asan_link_order=0:
    fi
    export ASAN_OPTIONS=${ASAN_OPTIONS:-${asan_order:-}detect_leaks=1:abort_on_error=0}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    unset TSAN_OPTIONS
  else
    option=-DEDGETRACK_TSAN=ON
    export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1 second_deadlock_stack=1 suppressions=$root/tools/tsan.supp}
    unset ASAN_OPTIONS UBSAN_OPTIONS LD_PRELOAD
  fi
  if [ ! -f "$build/build.ninja" ]; then
    cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$option" \
      -DEDGETRACK_BUILD_TESTS=ON -DEDGETRACK_BUILD_BENCHMARKS=OFF "${launcher[@]}" >/dev/null
  fi
  if [ ${#targets[@]} -gt 0 ]; then
    cmake --build "$build" -j"$(nproc)" --target "${targets[@]}"
  else
    cmake --build "$build" -j"$(nproc)"
  fi
  echo "sanitize.sh: $kind: ctest ${select[*]} ${ctest_args[*]}" >&2
  ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "${select[@]}" "${ctest_args[@]}" || rc=$?
done
exit "$rc"
