#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Prints edgetrack's poses as they arrive, and its status once a second, with no LCM module.

    PYTHONPATH=build/python python3 examples/python/print_poses.py [--url URL] [--count N]

(An installed edgetrack package needs no PYTHONPATH.) One line per pose: the daemon's frame
sequence, the target id, the position in millimetres and the orientation as roll (about the
camera's z), pitch (about x) and yaw (about y) in degrees, as `edgetrack monitor` prints them, and
the latency from the frame being available to the daemon to its pose being read here. That
latency compares CLOCK_MONOTONIC stamps, so it is right only on the daemon's host; elsewhere
--wall gives publish-to-receive over CLOCK_REALTIME, right as far as the two clocks agree.
"""
import argparse
import math
import sys
import time

from edgetrack import lcmt_pose, lcmt_status
from edgetrack.subscriber import Subscriber

STATES = {getattr(lcmt_status, n): n[len("STATE_"):]
          for n in dir(lcmt_status) if n.startswith("STATE_")}


def roll_pitch_yaw_deg(w, x, y, z):
    """(roll, pitch, yaw) in degrees of R = Rz(roll) * Ry(yaw) * Rx(pitch) (the monitor's)."""
    r00 = 1 - 2 * (y * y + z * z)
    r10 = 2 * (x * y + w * z)
    r20 = 2 * (x * z - w * y)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    return (math.degrees(math.atan2(r10, r00)), math.degrees(math.atan2(r21, r22)),
            math.degrees(math.asin(max(-1.0, min(1.0, -r20)))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--url", help="LCM URL (default: $LCM_DEFAULT_URL, else "
                                  "udpm://239.255.76.67:7667?ttl=0)")
    ap.add_argument("--channel", default="EDGETRACK_POSE",
                    help="pose channel (default %(default)s)")
    ap.add_argument("--status-channel", default="EDGETRACK_STATUS",
                    help="status channel, empty for none (default %(default)s)")
    ap.add_argument("--count", type=int, default=0, help="stop after this many poses (0: never)")
    ap.add_argument("--timeout", type=float, default=0,
                    help="with --count: give up after this many seconds, exit 1 (0: never)")
    ap.add_argument("--wall", action="store_true",
                    help="latency publish->receive over CLOCK_REALTIME (for another host)")
    args = ap.parse_args()

    poses = 0
    start = time.monotonic()
    with Subscriber(args.url) as sub:
        sub.subscribe(args.channel, lcmt_pose)
        if args.status_channel:
            sub.subscribe(args.status_channel, lcmt_status)
        print("listening on udpm://%s:%d, channel %s"
              % (sub.url.address, sub.url.port, args.channel), file=sys.stderr)
        try:
            while args.count == 0 or poses < args.count:
                if args.timeout and time.monotonic() - start > args.timeout:
                    break
                msg = sub.receive(timeout=3.0)
                if msg is None:
                    print("nothing for 3 s (wrong URL or network namespace, or no daemon?); %r"
                          % sub.stats, file=sys.stderr)
                    continue
                m = msg.value
                if isinstance(m, lcmt_status):
                    print("status  %-9s frames %d (dropped %d) %.1f Hz, poses %.1f Hz"
                          % (STATES.get(m.state, m.state), m.frames_received, m.frames_dropped,
                             m.frame_rate_hz, m.pose_rate_hz), flush=True)
                    continue
                poses += 1
                if args.wall:
                    latency_ms = (time.time_ns() // 1000 - m.publish_wall_utime) / 1e3
                else:
                    latency_ms = (msg.receive_utime - m.available_utime) / 1e3
                x, y, z = (v * 1e3 for v in m.position_m)
                roll, pitch, yaw = roll_pitch_yaw_deg(*m.orientation_wxyz)
                print("pose    #%-6d target %d  xyz [%8.3f %8.3f %8.3f] mm  "
                      "rpy [%7.2f %6.2f %6.2f] deg  latency %6.2f ms"
                      % (m.sequence, m.target_id, x, y, z, roll, pitch, yaw, latency_ms),
                      flush=True)
        except KeyboardInterrupt:
            pass
        s = sub.stats
        print("%d poses; %d malformed datagrams, %d undecodable messages, %d on other channels"
              % (poses, s.malformed, s.undecodable, s.ignored), file=sys.stderr)
    return 1 if args.count and poses < args.count else 0


if __name__ == "__main__":
    sys.exit(main())
