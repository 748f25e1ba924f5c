#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Progress lines of the long commands (render, calibrate, bench): on stderr with --progress, none
# without it when stderr is not a terminal (a file here), and stdout the same either way.
source "$(dirname "$0")/lib.sh"

expect_exit 0 "render --progress" -- "$EDGETRACK" render --out "$tmp/frames" --count 3 --progress
cp "$tmp/out" "$tmp/render-progress.out"
expect_in "$tmp/err" "render: 3/3 frames written" "render: the last progress line on stderr"
expect_exit 0 "render without --progress" -- "$EDGETRACK" render --out "$tmp/frames" --count 3
if grep -q '^render: ' "$tmp/err"; then fail "render: progress on a stderr that is no terminal"; else
  pass "render: no progress lines on a stderr that is no terminal"
fi
cmp -s "$tmp/out" "$tmp/render-progress.out" && pass "render: stdout the same with --progress" ||
  fail "render: stdout differs with --progress"

expect_exit 0 "calibrate --progress" -- "$EDGETRACK" calibrate --preset calibration --progress
expect_in "$tmp/err" "calibrate: 40/40 views rendered" "calibrate: rendering progress on stderr"
expect_in "$tmp/err" "calibrate: 40/40 views searched for the board" \
  "calibrate: search progress on stderr"
if grep -q '^calibrate: ' "$tmp/out"; then fail "calibrate: progress on stdout"; else
  pass "calibrate: nothing of it on stdout"
fi
expect_in "$tmp/out" "40 of 40 views show the board" "calibrate: stdout as before"

expect_exit 0 "bench --progress (short)" -- "$EDGETRACK" bench --seconds 0.05 --frames 4 \
  --noisy-frames 0 --progress
expect_in "$tmp/err" "bench: 7/7 measurements" "bench: the last progress line on stderr"
if grep -q '^bench: ' "$tmp/out"; then fail "bench: progress on stdout"; else
  pass "bench: nothing of it on stdout"
fi
finish
