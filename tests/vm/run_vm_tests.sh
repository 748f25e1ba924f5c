#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest's entry to the V4L2 tests that need a real driver: boots the vivid VM (vm_run.sh), runs
# the vivid test program inside it and turns its GoogleTest result into ctest's.
#
#   run_vm_tests.sh PATH/TO/capture_v4l2_vivid_test [extra gtest arguments...]
# VM_WORK (default /tmp/edgetrack-vm) keeps the unpacked kernel between runs.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:?usage: run_vm_tests.sh TEST_PROGRAM [gtest args]}
shift
work=${VM_WORK:-/tmp/edgetrack-vm}
name=$(basename "$bin")
start=$(date +%s)
bash "$here/vm_run.sh" --work "$work" --bin "$bin" --timeout 540 -- \
  "$name --gtest_color=no $*"
rc=$?
log=$work/console.log
passed=$(tr -d '\r' <"$log" 2>/dev/null | grep -c '^\[       OK \]')
failed=$(tr -d '\r' <"$log" 2>/dev/null | grep -cE '^\[  FAILED  \] .* \([0-9]+ ms\)$')
echo "vm tests: $(( $(date +%s) - start )) s in all, VM exit status $rc"
if [ "$rc" -eq 125 ]; then
  echo "vm tests: the VM could not be built or booted (see above)"
  failed=$((failed + 1))
elif [ "$rc" -ne 0 ] && [ "$failed" -eq 0 ]; then
  failed=1  # the program died without a GoogleTest verdict
fi
echo "$passed passed, $failed failed"
[ "$rc" -eq 0 ] && [ "$failed" -eq 0 ]
