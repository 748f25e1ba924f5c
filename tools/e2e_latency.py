#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Steady-state figures from a BENCH_LOG of tools/bench-e2e.sh (the monitor's JSON lines): per
# target, frame-available-to-received latency p50 / p99 / max and the share of poses over 10 ms,
# skipping the first WARMUP frames (default 90, 3 s at 30 Hz); and the status' detection cost.
#   python3 tools/e2e_latency.py LOG [WARMUP]
import json
import math
import sys


def pct(values, p):
    v = sorted(values)
    return v[max(1, min(len(v), math.ceil(p / 100 * len(v)))) - 1] if v else float("nan")


lines = [json.loads(line) for line in open(sys.argv[1]) if line.startswith("{")]
warmup = int(sys.argv[2]) if len(sys.argv) > 2 else 90
poses = [p for p in lines if p.get("type") == "pose"]
first = min((p["sequence"] for p in poses), default=0)
steady = [p for p in poses if p["sequence"] >= first + warmup]
groups = {"all": steady}
for p in steady:
    groups.setdefault(f"target {p['target_id']}", []).append(p)
for name, ps in groups.items():
    lat = [p["latency_ms"] for p in ps]
    late = sum(1 for x in lat if x > 10)
    print(f"{name}: {len(lat)} poses, latency p50 {pct(lat, 50):.3f} ms p99 {pct(lat, 99):.3f} ms "
          f"max {max(lat, default=float('nan')):.3f} ms, {100 * late / max(len(lat), 1):.1f} % > 10 ms")
status = [s for s in lines if s.get("type") == "status" and "detection_cpu_share" in s]
if status:
    shares = [s["detection_cpu_share"] for s in status[1:]] or [status[0]["detection_cpu_share"]]
    print(f"detection: {len(shares)} status intervals, share of a core mean {sum(shares) / len(shares):.3f} "
          f"max {max(shares):.3f}; {status[-1]['detections_run']} run, "
          f"{status[-1]['detections_skipped']} skipped for budget")
