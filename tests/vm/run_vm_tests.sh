#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest's entry to the V4L2 tests that need a real driver: boots the vivid VM (vm_run.sh), runs
# GoogleTest programs inside it and turns their results into ctest's.
#
#   run_vm_tests.sh [options] PROGRAM [gtest args...] [--then PROGRAM2 [gtest args...]]...
#     --name NAME       keep this run's initramfs and console log in VM_WORK/NAME (runs with
#                       different names can share VM_WORK, and so the unpacked kernel)
#     --bin FILE        another program (with its shared libraries) for /opt/bin in the VM
#     --file SRC:DEST   a file or folder copied into the VM
#     --setup 'CMD'     shell command run in the VM before the first program
# The programs run one after the other in one boot; each one's failure counts.
# VM_WORK (default /tmp/edgetrack-vm) keeps the unpacked kernel between runs.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=${VM_WORK:-/tmp/edgetrack-vm}
name=""
setup=""
extra=()
while [ $# -gt 0 ]; do
  case $1 in
    --name) name=$2; shift 2 ;;
    --bin) extra+=(--bin "$2"); shift 2 ;;
    --file) extra+=(--file "$2"); shift 2 ;;
    --setup) setup=$2; shift 2 ;;
    *) break ;;
  esac
done
bin=${1:?usage: run_vm_tests.sh [options] TEST_PROGRAM [gtest args] [--then PROGRAM ...]}
shift
# The command run inside: each program with its arguments, the first non-zero status kept.
cmd="rc=0"
[ -n "$setup" ] && cmd="$cmd; { $setup; } || { echo 'vm setup failed'; rc=1; }"
prog=$(basename "$bin")
args=""
flush() { cmd="$cmd; $prog --gtest_color=no $args; r=\$?; [ \$rc -eq 0 ] && rc=\$r"; }
for a in "$@"; do
  if [ "$a" = "--then" ]; then
    flush
    prog=""
    args=""
  elif [ -z "$prog" ]; then
    prog=$(basename "$a")
  else
    args="$args '$a'"
  fi
done
flush
cmd="$cmd; exit \$rc"
start=$(date +%s)
named=()
[ -n "$name" ] && named=(--name "$name")
bash "$here/vm_run.sh" --work "$work" "${named[@]}" --bin "$bin" "${extra[@]}" --timeout 540 -- \
  "$cmd"
rc=$?
log=$work/${name:+$name/}console.log
passed=$(tr -d '\r' <"$log" 2>/dev/null | grep -c '^\[       OK \]')
failed=$(tr -d '\r' <"$log" 2>/dev/null | grep -cE '^\[  FAILED  \] .* \([0-9]+ ms\)$')
echo "vm tests: $(( $(date +%s) - start )) s in all, VM exit status $rc"
if [ "$rc" -eq 125 ]; then
  echo "vm tests: the VM could not be built or booted (see above)"
  failed=$((failed + 1))
elif [ "$rc" -ne 0 ] && [ "$failed" -eq 0 ]; then
  failed=1  # a program died without a GoogleTest verdict
fi
echo "$passed passed, $failed failed"
[ "$rc" -eq 0 ] && [ "$failed" -eq 0 ]
