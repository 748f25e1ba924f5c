# SPDX-License-Identifier: Apache-2.0
"""Sends hand-made LCM datagrams to a multicast group, as anyone on the group could: only ever run
inside a private network namespace (tools/netns-run.sh).

    lcm_spoof.py GROUP PORT crash   the 547-byte LC03 fragment whose offset + size wraps past 2^32
    lcm_spoof.py GROUP PORT poses   spoofed, backwards, absurd and stale lcmt_pose messages
"""
import socket
import struct
import sys
import time

from edgetrack.lcmt_pose import lcmt_pose

CHANNEL = b"EDGETRACK_POSE"


def now_us():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000


def sender():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    return s


def crash_packet():
    header = struct.pack(">IIIIHH", 0x4C433033, 1, 1000, 0xFFFFFF00, 0, 2) + CHANNEL + b"\0"
    return header + bytes(547 - len(header))


def pose(sequence, camera_id=3, target_id=7, z=0.5, exposure_age_us=5000, clock_offset_us=0):
    m = lcmt_pose()
    t = now_us() + clock_offset_us
    m.sequence = sequence
    m.exposure_utime = t - exposure_age_us
    m.available_utime = t - 1000
    m.publish_utime = t
    m.publish_wall_utime = time.time_ns() // 1000
    m.camera_id = camera_id
    m.target_id = target_id
    m.target_kind = lcmt_pose.KIND_APRILTAG
    m.position_m = [0.01, 0.02, z]
    m.orientation_wxyz = [1.0, 0.0, 0.0, 0.0]
    m.flags = lcmt_pose.FLAG_FOUND
    m.corner_count = 4
    m.tag_count = 1
    m.tag_ids[0] = target_id
    return m.encode()


def main():
    group, port, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    a = sender()
    seq = [0]

    def send(sock, payload):
        seq[0] += 1
        sock.sendto(struct.pack(">II", 0x4C433032, seq[0]) + CHANNEL + b"\0" + payload,
                    (group, port))
        time.sleep(0.01)

    if mode == "crash":
        a.sendto(crash_packet(), (group, port))
        time.sleep(0.2)
        for s in range(1, 4):  # the monitor still works afterwards
            send(a, pose(s))
        return
    b = sender()
    for s in range(1, 11):
        send(a, pose(s))                       # 10 good poses of camera 3
    send(a, pose(5))                           # sequence going backwards
    send(a, pose(30))                          # a gap of 19
    send(a, pose(31, z=-5.0))                  # behind the camera
    send(a, pose(32, z=1e300))                 # absurdly far
    send(a, pose(33, exposure_age_us=5_000_000))  # exposed 5 s before publication
    send(a, pose(34, clock_offset_us=-3_000_000))  # in sequence, but another host's clock
    send(b, pose(100))                         # a second publisher claiming camera 3
    send(b, pose(1, camera_id=4))              # another camera: fine
    send(b, pose(2, camera_id=4))


if __name__ == "__main__":
    main()
