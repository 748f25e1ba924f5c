#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack log2csv on hand-made LCM logs: a header claiming 2 GiB of data, a bad header mid-log
# (the events after it still read), a log cut short mid-event; each reported with counts and exit
# 65. A good log exits 0, and its pose rows carry the covariance's 21 upper-triangle entries.
source "$(dirname "$0")/lib.sh"

python3 - "$tmp" <<'PY'
import struct, sys
from edgetrack.lcmt_pose import lcmt_pose
out = sys.argv[1]

def pose(seq):
    m = lcmt_pose()
    m.sequence = seq
    m.camera_id = 3
    m.target_id = 7
    m.target_kind = lcmt_pose.KIND_APRILTAG
    m.position_m = [0.01, 0.02, 0.5]
    m.orientation_wxyz = [1.0, 0.0, 0.0, 0.0]
    m.flags = lcmt_pose.FLAG_FOUND
    m.covariance_valid = True
    m.covariance = [float(10 * i + j + 1) for i in range(6) for j in range(6)]
    return m.encode()

def event(num, data, channel=b"EDGETRACK_POSE", datalen=None):
    n = len(data) if datalen is None else datalen
    return struct.pack(">IqqiI", 0xEDA1DA01, num, 1_700_000_000_000_000 + num, len(channel),
                       n) + channel + data

open(out + "/huge.lcmlog", "wb").write(event(0, bytes(64), datalen=0x7FFFFFFF))
good = event(0, pose(1)) + event(1, pose(2)) + event(2, pose(3)) + event(3, pose(4))
open(out + "/good.lcmlog", "wb").write(good)
bad = event(1, pose(2), datalen=0x7FFFFFF0)
open(out + "/midbad.lcmlog", "wb").write(event(0, pose(1)) + bad + event(2, pose(3)) +
                                         event(3, pose(4)))
open(out + "/midbad.skipped", "w").write(str(len(bad)))
open(out + "/cut.lcmlog", "wb").write(good[:len(good) - 100])
PY
[ "$(stat -c %s "$tmp/huge.lcmlog")" = 106 ] || fail "huge.lcmlog is not 106 bytes"

expect_exit 65 "a header claiming 0x7FFFFFFF bytes (106-byte log)" -- \
  "$EDGETRACK" log2csv "$tmp/huge.lcmlog"
expect_in "$tmp/err" "1 bad event headers, 106 bytes skipped" "the bad header is counted"

expect_exit 65 "a bad header mid-log" -- "$EDGETRACK" log2csv "$tmp/midbad.lcmlog"
[ "$(grep -c '^[0-9]' "$tmp/out")" = 3 ] && pass "the 3 events around it are written" ||
  fail "rows: $(grep -c '^[0-9]' "$tmp/out"), wanted 3"
expect_in "$tmp/err" "1 bad event headers, $(cat "$tmp/midbad.skipped") bytes skipped" \
  "the bytes skipped are counted"
expect_in "$tmp/err" "3 events, 3 lcmt_pose messages" "the events read are counted"

expect_exit 65 "a log cut short mid-event" -- "$EDGETRACK" log2csv "$tmp/cut.lcmlog"
expect_in "$tmp/err" "truncated: the last event is cut short" "the truncation is reported"
[ "$(grep -c '^[0-9]' "$tmp/out")" = 3 ] && pass "the 3 whole events are written" ||
  fail "rows: $(grep -c '^[0-9]' "$tmp/out"), wanted 3"

expect_exit 0 "a good log" -- "$EDGETRACK" log2csv "$tmp/good.lcmlog"
python3 - "$tmp/out" <<'PY' && pass "covariance: 21 upper-triangle columns" || fail "covariance"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, len(rows)
names = ["cov_%d_%d" % (i, j) for i in range(6) for j in range(i, 6)]
assert len(names) == 21 and all(n in rows[0] for n in names), list(rows[0])
for i in range(6):
    for j in range(i, 6):
        assert float(rows[0]["cov_%d_%d" % (i, j)]) == 10 * i + j + 1, (i, j)
assert rows[0]["covariance_valid"] == "1"
PY
finish
