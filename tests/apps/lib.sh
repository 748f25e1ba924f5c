# SPDX-License-Identifier: Apache-2.0
# Helpers for the whole-program tests: counted checks and one closing line.
set -uo pipefail
passed=0
failed=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

pass() { passed=$((passed + 1)); echo "ok   $*"; }
fail() { failed=$((failed + 1)); echo "FAIL $*"; }

# expect_exit CODE NAME -- CMD...: runs CMD, checks its exit status, keeps stdout/stderr in
# $tmp/out and $tmp/err.
expect_exit() {
  local want=$1 name=$2
  shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" -eq "$want" ]; then pass "$name (exit $got)"; else
    fail "$name: exit $got, wanted $want"
    sed 's/^/     | /' "$tmp/err" | head -20
  fi
}

# expect_in FILE TEXT NAME: FILE contains TEXT.
expect_in() {
  if grep -qF -- "$2" "$1"; then pass "$3"; else
    fail "$3: '$2' not in $(basename "$1")"
    sed 's/^/     | /' "$1" | head -20
  fi
}

finish() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
