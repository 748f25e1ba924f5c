# SPDX-License-Identifier: Apache-2.0
# Unit tests of the extrapolation in examples/python/sim_loop.py: constant linear and angular
# velocity continued exactly, held past the cap, and the clock offset's sliding minimum.
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python"))
import sim_loop  # noqa: E402
from edgetrack import lcmt_pose  # noqa: E402


def about_z(angle):
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def pose(t_us, x, angle):
    p = lcmt_pose()
    p.exposure_utime = t_us
    p.position_m = [x, 0.0, 0.3]
    p.orientation_wxyz = list(about_z(angle))
    return p


class TrackTest(unittest.TestCase):
    def test_constant_velocity_continued(self):
        dut = sim_loop.Track()
        dut.add(pose(1_000_000, 0.010, 0.10), 0)
        dut.add(pose(1_033_000, 0.020, 0.20), 0)
        position, orientation, ahead = dut.at(1_049_500, 100_000)
        self.assertEqual(ahead, 16_500)
        self.assertAlmostEqual(position[0], 0.025, places=12)
        self.assertAlmostEqual(position[2], 0.3, places=12)
        for got, want in zip(orientation, about_z(0.25)):
            self.assertAlmostEqual(got, want, places=12)

    def test_held_past_the_cap_and_before_the_last(self):
        dut = sim_loop.Track()
        dut.add(pose(0, 0.0, 0.0), 0)
        dut.add(pose(10_000, 0.001, 0.0), 0)
        self.assertAlmostEqual(dut.at(1_000_000, 20_000)[0][0], 0.003, places=12)
        self.assertEqual(dut.at(5_000, 20_000)[0][0], 0.001)

    def test_one_pose_is_held_and_old_poses_ignored(self):
        dut = sim_loop.Track()
        dut.add(pose(10_000, 0.001, 0.0), 0)
        self.assertEqual(dut.at(50_000, 100_000)[0][0], 0.001)
        dut.add(pose(5_000, 0.5, 0.0), 0)
        self.assertEqual(len(dut.samples), 1)

    def test_rotation_across_the_hemisphere(self):
        dut = sim_loop.Track()
        q0 = about_z(3.0)
        q1 = tuple(-v for v in about_z(3.1))  # the same rotation as about_z(3.1), sign flipped
        a = lcmt_pose()
        a.exposure_utime, a.orientation_wxyz = 0, list(q0)
        b = lcmt_pose()
        b.exposure_utime, b.orientation_wxyz = 10, list(q1)
        dut.add(a, 0)
        dut.add(b, 0)
        got = dut.at(20, 100)[1]
        want = about_z(3.2)
        self.assertAlmostEqual(abs(sum(g * w for g, w in zip(got, want))), 1.0, places=12)


class OffsetTest(unittest.TestCase):
    def test_sliding_minimum(self):
        dut = sim_loop.OffsetEstimate(window_us=100)
        self.assertIsNone(dut.value())
        for t, offset in [(0, 50), (10, 30), (20, 40), (60, 35)]:
            dut.add(t, offset)
        self.assertEqual(dut.value(), 30)
        dut.add(115, 45)  # (10, 30) has left the window
        self.assertEqual(dut.value(), 35)


if __name__ == "__main__":
    unittest.main()
