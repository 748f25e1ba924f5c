#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""A fixed-rate simulation loop fed by edgetrack: the pose of every target, now, at every step.

    PYTHONPATH=build/python python3 examples/python/sim_loop.py [--rate-hz 100] [--duration S]

The loop runs at --rate-hz (100 Hz by default; 1000 needs a core to itself). At each step it reads
every pose that has arrived (without waiting), keeps the last two per target and extrapolates
linearly from them to the present: position at constant velocity, orientation at constant
angular velocity. That is the step where a simulation would set its objects' poses; here the
result is printed --print-hz times a second, with how far past the last pose's exposure it was
extrapolated (that includes the camera's exposure and readout, the tracking and the network).

The present is in the daemon's clock: poses are stamped at exposure in the daemon host's
CLOCK_MONOTONIC, so the offset to this host's clock is estimated as the least (receive time -
publish time) over the last 10 s, which is the clock offset plus the least network delay (about
0 on the daemon's host). Extrapolation stops --max-extrapolation-s after the last pose (the pose
is then held), and a target not seen for --stale-s is reported lost and not used.
"""
import argparse
import collections
import math
import sys
import time

from edgetrack import lcmt_pose
from edgetrack.subscriber import Subscriber


def monotonic_us():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def quat_pow(q, s):
    """q^s for a unit quaternion q: the same axis, s times the angle (the shorter way round)."""
    w, x, y, z = q if q[0] >= 0 else tuple(-v for v in q)
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    half = math.atan2(n, w) * s
    k = math.sin(half) / n
    return (math.cos(half), x * k, y * k, z * k)


class Track:
    """The last two poses of one target and its extrapolation."""

    def __init__(self):
        self.samples = collections.deque(maxlen=2)  # (exposure_utime, position_m, orientation_wxyz)
        self.last_receive_us = 0

    def add(self, pose, receive_us):
        if self.samples and pose.exposure_utime <= self.samples[-1][0]:
            return  # a repeat or a late pose: keep the newer
        self.samples.append((pose.exposure_utime, tuple(pose.position_m),
                             tuple(pose.orientation_wxyz)))
        self.last_receive_us = receive_us

    def at(self, t_us, max_extrapolation_us):
        """Position (m) and orientation (w, x, y, z) at t_us in the daemon's clock, and how far
        (us) past the last pose that is."""
        t1, p1, q1 = self.samples[-1]
        ahead = min(max(t_us - t1, 0), max_extrapolation_us)
        if len(self.samples) < 2 or ahead == 0:
            return p1, q1, ahead
        t0, p0, q0 = self.samples[0]
        s = ahead / (t1 - t0)
        position = tuple(b + (b - a) * s for a, b in zip(p0, p1))
        # R(t) = (R1 R0^-1)^s R1: the rotation from the second-last to the last pose, continued.
        step = quat_mul(q1, (q0[0], -q0[1], -q0[2], -q0[3]))
        orientation = quat_mul(quat_pow(step, s), q1)
        return position, orientation, ahead


class OffsetEstimate:
    """Least (receive - publish) over a sliding window, kept in a monotonic deque."""

    def __init__(self, window_us):
        self.window_us = window_us
        self.values = collections.deque()  # (receive_us, offset_us), offsets increasing

    def add(self, receive_us, offset_us):
        while self.values and self.values[-1][1] >= offset_us:
            self.values.pop()
        self.values.append((receive_us, offset_us))
        while self.values[0][0] < receive_us - self.window_us:
            self.values.popleft()

    def value(self):
        return self.values[0][1] if self.values else None


def describe(state):
    """One printed line's worth of the simulation's state."""
    if not state:
        return "  | no pose yet"
    line = ""
    for (camera, target), s in sorted(state.items()):
        if s is None:
            line += "  | camera %d target %d lost" % (camera, target)
            continue
        (x, y, z), q, ahead_us = s
        line += ("  | camera %d target %d xyz [%8.3f %8.3f %8.3f] mm q [%6.3f %6.3f %6.3f %6.3f]"
                 " extrapolated %5.1f ms" % (camera, target, x * 1e3, y * 1e3, z * 1e3, *q,
                                             ahead_us / 1e3))
    return line


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--url", help="LCM URL (default: $LCM_DEFAULT_URL, else "
                                  "udpm://239.255.76.67:7667?ttl=0)")
    ap.add_argument("--channel", default="EDGETRACK_POSE",
                    help="pose channel (default %(default)s)")
    ap.add_argument("--rate-hz", type=float, default=100.0,
                    help="simulation rate (default %(default)s)")
    ap.add_argument("--print-hz", type=float, default=2.0, help="print rate (default %(default)s)")
    ap.add_argument("--duration", type=float, default=0, help="seconds to run (0: until Ctrl-C)")
    ap.add_argument("--max-extrapolation-s", type=float, default=0.1,
                    help="hold the pose this long after the last one (default %(default)s)")
    ap.add_argument("--stale-s", type=float, default=0.5,
                    help="a target not seen this long is lost (default %(default)s)")
    args = ap.parse_args()
    if not 0 < args.rate_hz <= 10000 or not 0 < args.print_hz <= args.rate_hz:
        ap.error("need 0 < --print-hz <= --rate-hz <= 10000")

    period = 1.0 / args.rate_hz
    max_extrapolation_us = int(args.max_extrapolation_s * 1e6)
    stale_us = int(args.stale_s * 1e6)
    tracks = {}  # (camera_id, target_id) -> Track
    offset = OffsetEstimate(10_000_000)
    steps = late = 0
    with Subscriber(args.url) as sub:
        sub.subscribe(args.channel, lcmt_pose)
        start = time.monotonic()
        next_step = next_print = start
        try:
            while not args.duration or time.monotonic() - start < args.duration:
                # Everything that has arrived, without waiting.
                while (msg := sub.receive(timeout=0)) is not None:
                    pose = msg.value
                    track = tracks.setdefault((pose.camera_id, pose.target_id), Track())
                    track.add(pose, msg.receive_utime)
                    offset.add(msg.receive_utime, msg.receive_utime - pose.publish_utime)
                # The simulation step: set each object's pose (here, kept for printing).
                now_us = monotonic_us()
                state = {}
                if offset.value() is not None:
                    daemon_now_us = now_us - offset.value()
                    for key, track in tracks.items():
                        lost = now_us - track.last_receive_us > stale_us
                        state[key] = None if lost else track.at(daemon_now_us, max_extrapolation_us)
                steps += 1
                if time.monotonic() >= next_print:
                    next_print += 1.0 / args.print_hz
                    elapsed = time.monotonic() - start
                    print("t %7.2f s  loop %7.1f Hz (%d late)%s"
                          % (elapsed, steps / max(elapsed, 1e-9), late, describe(state)),
                          flush=True)
                next_step += period
                delay = next_step - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                else:
                    late += 1
                    if delay < -period:  # more than a step behind: drop the missed steps
                        next_step = time.monotonic()
        except KeyboardInterrupt:
            pass
        elapsed = time.monotonic() - start
        s = sub.stats
        print("%d steps in %.2f s (%.1f Hz, %d late); %d poses; %d malformed datagrams, "
              "%d undecodable" % (steps, elapsed, steps / max(elapsed, 1e-9), late, s.messages,
                                  s.malformed, s.undecodable), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
