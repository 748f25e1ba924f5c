#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The whole test suite: installs what is missing, checks the formatting, builds, runs every test
# with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
bash "$root/tools/install-deps.sh"

# Every tracked C++ file as clang-format (.clang-format) writes it; first, since it takes seconds.
if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  unformatted=$(cd "$root" && git ls-files -z -- '*.cpp' '*.cc' '*.h' '*.hpp' |
    xargs -0 -r clang-format --dry-run 2>&1 |
    sed -n 's/^\([^ :][^:]*\):[0-9]*:[0-9]*: warning: code should be clang-formatted.*/\1/p' |
    sort -u)
  if [ -n "$unformatted" ]; then
    echo "test.sh: not clang-formatted (run clang-format -i on them):" >&2
    echo "$unformatted" | sed 's/^/  /' >&2
    exit 1
  fi
else
  echo "test.sh: not a git checkout, formatting not checked" >&2
fi

# Everything, tests and benchmarks included, also in a build folder that tools/demo.sh configured
# without them; warnings are errors here (and so in CI), not in a user's own build.
bash "$root/tools/build.sh" -DEDGETRACK_BUILD_TESTS=ON -DEDGETRACK_BUILD_BENCHMARKS=ON \
  -DEDGETRACK_WERROR=ON

# Every test runs once, except those labelled vm: vivid under qemu's software CPU can miss frames
# when the emulation falls behind, so a vm test that fails gets one more run (ctest reports both).
# Both passes run even when the first fails, and either failing fails the suite.
rc=0
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -LE '^vm$' "$@" || rc=$?
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -L '^vm$' --repeat until-pass:2 "$@" ||
  rc=$?
exit "$rc"
