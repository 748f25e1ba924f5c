#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Receives the daemon's poses, status and truth with edgetrack.subscriber over real LCM multicast
# and checks their content; exits 1 naming every check that failed. Run by python_lcm_test.sh
# inside a private network namespace. With --inject, once the first pose is in, it also sends
# malformed datagrams and one message of the wrong type to the group and checks that exactly
# those are counted.
import argparse
import json
import math
import socket
import struct
import sys
import time

from edgetrack import lcmt_pose, lcmt_status, lcmt_truth
from edgetrack.subscriber import MAGIC_SHORT, Subscriber

problems = []


def check(ok, what):
    if not ok:
        problems.append(what)
    return ok


def finite(values):
    return all(math.isfinite(v) for v in values)


def inject(url, pose_channel):
    """Sends 5 malformed datagrams and 1 undecodable message; returns (5, 1)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    header = struct.pack(">II", MAGIC_SHORT, 1)
    malformed = [b"LC0", b"LC01" + b"\0" * 40, header + pose_channel.encode(),
                 header + b"C" * 100 + b"\0payload", header + b"\0" + lcmt_pose().encode()]
    wrong_type = header + pose_channel.encode() + b"\0" + lcmt_status().encode()
    for data in malformed + [wrong_type]:
        s.sendto(data, (url.address, url.port))
    s.close()
    return len(malformed), 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url")
    ap.add_argument("--pose-channel", default="EDGETRACK_POSE")
    ap.add_argument("--count", type=int, default=30, help="poses to receive")
    ap.add_argument("--timeout", type=float, default=60)
    ap.add_argument("--target-id", type=int, default=7)
    ap.add_argument("--z-range", type=float, nargs=2, default=(0.25, 0.35), help="metres")
    ap.add_argument("--inject", action="store_true")
    args = ap.parse_args()

    poses, status, truth = [], [], {}
    expected_malformed = expected_undecodable = 0
    sender_sequence = {}
    with Subscriber(args.url) as sub:
        sub.subscribe(args.pose_channel, lcmt_pose)  # exact name, typed
        sub.subscribe("EDGETRACK_(STATUS|TRUTH)", regex=True)  # by fingerprint
        deadline = time.monotonic() + args.timeout
        # After the poses, wait for the status of a later interval too.
        while (len(poses) < args.count or len(status) < 2) and time.monotonic() < deadline:
            msg = sub.receive(timeout=max(deadline - time.monotonic(), 0))
            if msg is None:
                break
            last = sender_sequence.get(msg.sender)
            if last is not None:
                check(0 < (msg.sequence - last) % 2**32 < 2**31,
                      "LCM sequence of %s: %d after %d" % (msg.sender, msg.sequence, last))
            sender_sequence[msg.sender] = msg.sequence
            v = msg.value
            if msg.channel == args.pose_channel:
                if len(poses) < args.count:
                    poses.append(v)
                if args.inject and not expected_malformed:
                    expected_malformed, expected_undecodable = inject(sub.url, args.pose_channel)
            elif msg.channel == "EDGETRACK_STATUS":
                check(isinstance(v, lcmt_status), "EDGETRACK_STATUS carries %s" % type(v).__name__)
                status.append(v)
            else:
                check(isinstance(v, lcmt_truth), "EDGETRACK_TRUTH carries %s" % type(v).__name__)
                truth[(v.target_id, v.sequence)] = v
        # Whatever else is already queued (the injected datagrams among it).
        time.sleep(0.2)
        while sub.receive(timeout=0) is not None:
            pass
        stats = sub.stats

    check(len(poses) == args.count, "only %d of %d poses" % (len(poses), args.count))
    compared = 0
    for a, b in zip(poses, poses[1:]):
        check(b.sequence > a.sequence, "pose sequence %d after %d" % (b.sequence, a.sequence))
    for p in poses:
        tag = "pose #%d: " % p.sequence
        check(p.target_id == args.target_id, tag + "target_id %d, not %d" % (p.target_id, args.target_id))
        check(p.target_kind == lcmt_pose.KIND_CHECKERBOARD, tag + "target_kind %d" % p.target_kind)
        check(p.flags & lcmt_pose.FLAG_FOUND, tag + "FLAG_FOUND not set")
        numbers = [*p.position_m, *p.orientation_wxyz, *p.covariance, p.reprojection_error_px,
                   p.processing_us, p.ambiguity]
        if not check(finite(numbers), tag + "a value is not finite"):
            continue
        z = p.position_m[2]
        check(z > 0, tag + "z %.4f m not in front of the camera" % z)
        check(args.z_range[0] <= z <= args.z_range[1], tag + "z %.4f m outside %s" % (z, args.z_range))
        check(abs(math.sqrt(sum(q * q for q in p.orientation_wxyz)) - 1) < 1e-9, tag + "quaternion not unit")
        check(0 < p.exposure_utime <= p.available_utime <= p.publish_utime,
              tag + "stamps out of order: %d %d %d" % (p.exposure_utime, p.available_utime, p.publish_utime))
        check(0 <= p.reprojection_error_px < 0.5, tag + "reprojection %.3f px" % p.reprojection_error_px)
        check(p.corner_count == 54, tag + "%d corners, not 54" % p.corner_count)
        t = truth.get((p.target_id, p.sequence))
        if t is not None:
            compared += 1
            error_mm = 1e3 * math.dist(p.position_m, t.position_m)
            check(error_mm < 1.0, tag + "%.3f mm from the truth" % error_mm)
    check(compared >= args.count // 2, "only %d poses had their truth" % compared)

    check(len(status) >= 2, "%d status messages" % len(status))
    for a, b in zip(status, status[1:]):
        check(b.utime > a.utime, "status utime %d after %d" % (b.utime, a.utime))
        check(b.frames_received >= a.frames_received, "frames_received went back")
    if status:
        s = status[-1]
        check(s.state == lcmt_status.STATE_RUNNING, "last status state %d, not RUNNING" % s.state)
        check(s.num_targets == 1 and s.target_id[0] == args.target_id,
              "status targets %s" % list(s.target_id[:s.num_targets]))
        check(s.frame_rate_hz > 0 and s.poses_published > 0,
              "status frame rate %.1f Hz, %d poses" % (s.frame_rate_hz, s.poses_published))
        check(finite([s.frame_rate_hz, s.pose_rate_hz, *s.target_found_rate]), "status value not finite")

    check(stats.malformed == expected_malformed,
          "%d malformed datagrams counted, %d sent (%s)" % (stats.malformed, expected_malformed, stats.last_problem))
    check(stats.undecodable == expected_undecodable,
          "%d undecodable counted, %d sent (%s)" % (stats.undecodable, expected_undecodable, stats.last_problem))

    print(json.dumps({"poses": len(poses), "status": len(status), "truth_compared": compared,
                      "first_z_m": poses[0].position_m[2] if poses else None,
                      "stats": {k: v for k, v in stats.as_dict().items() if k != "last_problem"}}))
    for p in problems[:20]:
        print("FAIL: " + p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
