#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack monitor without a daemon: which LCM URL it listens on (--url, else $LCM_DEFAULT_URL,
# else the daemon's default), a bad URL refused, and a warning on stderr when nothing arrives.
# memq:// is in-process, so nothing here touches the network.
source "$(dirname "$0")/lib.sh"

LCM_DEFAULT_URL=memq:// expect_exit 0 "monitor with LCM_DEFAULT_URL" -- \
  "$EDGETRACK" monitor --timeout 0.3
expect_in "$tmp/out" "listening on memq:// (LCM_DEFAULT_URL)" "LCM_DEFAULT_URL is honoured"

LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=1 expect_exit 0 "--url beats LCM_DEFAULT_URL" -- \
  "$EDGETRACK" monitor --url memq:// --timeout 0.3
expect_in "$tmp/out" "listening on memq:// (--url)" "--url is used"

LCM_DEFAULT_URL=udpm://10.1.2.3:7667 expect_exit 64 "a bad LCM_DEFAULT_URL is refused" -- \
  "$EDGETRACK" monitor --timeout 0.3
expect_in "$tmp/err" 'LCM_DEFAULT_URL: "udpm://10.1.2.3:7667": "10.1.2.3" is not an IPv4 multicast' \
  "the refusal names the variable and the reason"
expect_exit 64 "a bad --url is refused" -- "$EDGETRACK" monitor --url memq://x --timeout 0.3
expect_in "$tmp/err" '--url: "memq://x"' "the refusal names --url"

# Nothing publishes on this memq://: after 3 s the monitor says where it is listening, once.
expect_exit 0 "monitor with nobody publishing" -- "$EDGETRACK" monitor --url memq:// --timeout 4.5
expect_in "$tmp/err" "no message on EDGETRACK_POSE for 3 s: is edgetrackd running, and on this LCM URL (memq://)" \
  "silence is reported on stderr"
[ "$(grep -c "no message on" "$tmp/err")" -eq 1 ] && pass "silence is reported once" ||
  fail "silence reported $(grep -c "no message on" "$tmp/err") times"
finish
