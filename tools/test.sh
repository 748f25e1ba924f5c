#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The whole test suite: installs what is missing, builds, runs every test with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
# Everything, tests and benchmarks included, also in a build folder that tools/demo.sh configured
# without them; warnings are errors here (and so in CI), not in a user's own build.
bash "$root/tools/build.sh" -DEDGETRACK_BUILD_TESTS=ON -DEDGETRACK_BUILD_BENCHMARKS=ON \
  -DEDGETRACK_WERROR=ON
# A test that fails once gets one more run, and ctest reports both: the V4L2 test in the VM
# (vivid under qemu's software CPU) can miss frames when the emulation falls behind.
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --repeat until-pass:2 "$@"
