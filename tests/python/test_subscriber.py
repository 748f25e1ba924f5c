# SPDX-License-Identifier: Apache-2.0
# Unit tests of edgetrack.subscriber: LCM URLs, the wire format and the Receiver's counting, on
# hand-made packets (run: PYTHONPATH=BUILD/python python3 -m unittest discover -s tests/python).
import os
import random
import struct
import sys
import unittest
from unittest import mock

import edgetrack
from edgetrack import lcmt_pose, lcmt_status, lcmt_truth
from edgetrack import subscriber as sub


def pose(sequence=5, target_id=7, z=0.3):
    p = lcmt_pose()
    p.sequence = sequence
    p.target_id = target_id
    p.target_kind = lcmt_pose.KIND_CHECKERBOARD
    p.position_m = [0.01, -0.02, z]
    p.orientation_wxyz = [1.0, 0.0, 0.0, 0.0]
    p.flags = lcmt_pose.FLAG_FOUND
    return p


def short(channel, payload, sequence=1, magic=sub.MAGIC_SHORT):
    return struct.pack(">II", magic, sequence) + channel + b"\0" + payload


def fragments(channel, payload, size, sequence=9):
    """payload split into LC03 fragments carrying at most size bytes of data each."""
    pieces = [payload[i:i + size] for i in range(0, len(payload), size)]
    out = []
    for n, piece in enumerate(pieces):
        head = struct.pack(">IIIIHH", sub.MAGIC_FRAGMENT, sequence, len(payload), n * size, n, len(pieces))
        out.append(head + (channel + b"\0" if n == 0 else b"") + piece)
    return out


class UrlTest(unittest.TestCase):
    def test_full_url(self):
        self.assertEqual(sub.parse_url("udpm://239.255.76.67:7667?ttl=0"),
                         sub.LcmUrl("239.255.76.67", 7667, 0, None))

    def test_options(self):
        self.assertEqual(sub.parse_url("udpm://239.1.2.3:9000?ttl=1&recv_buf_size=2097152"),
                         sub.LcmUrl("239.1.2.3", 9000, 1, 2097152))
        self.assertEqual(sub.parse_url("udpm://239.1.2.3:9000?recv_buf_size=100,ttl=255").ttl, 255)

    def test_port_and_group_default_as_in_lcm(self):
        self.assertEqual(sub.parse_url("udpm://224.0.0.1"), sub.LcmUrl("224.0.0.1", 7667, 0, None))
        self.assertEqual(sub.parse_url("udpm://"), sub.LcmUrl("239.255.76.67", 7667, 0, None))

    def test_environment_then_default(self):
        with mock.patch.dict(os.environ, {"LCM_DEFAULT_URL": "udpm://239.9.9.9:1234"}):
            self.assertEqual(sub.parse_url(None), sub.LcmUrl("239.9.9.9", 1234, 0, None))
            self.assertEqual(sub.parse_url("udpm://239.1.1.1:1"), sub.LcmUrl("239.1.1.1", 1, 0, None))
        with mock.patch.dict(os.environ, {"LCM_DEFAULT_URL": ""}):
            self.assertEqual(sub.parse_url(None), sub.parse_url(sub.DEFAULT_URL))
        with mock.patch.dict(os.environ):
            os.environ.pop("LCM_DEFAULT_URL", None)
            self.assertEqual(sub.parse_url(""), sub.LcmUrl("239.255.76.67", 7667, 0, None))

    def test_refused(self):
        for url, why in [
            ("239.255.76.67:7667", "must look like"),
            ("memq://", "only udpm"),
            ("file:///tmp/x.lcm", "only udpm"),
            ("udpm://192.168.1.1:7667", "not an IPv4 multicast"),
            ("udpm://240.0.0.1:7667", "not an IPv4 multicast"),
            ("udpm://239.1:7667", "not an IPv4 multicast"),
            ("udpm://example.org:7667", "not an IPv4 multicast"),
            ("udpm://239.255.76.67:0", "port"),
            ("udpm://239.255.76.67:65536", "port"),
            ("udpm://239.255.76.67:76a", "port"),
            ("udpm://239.255.76.67:", "port"),
            ("udpm://239.255.76.67:7667?ttl=256", "ttl"),
            ("udpm://239.255.76.67:7667?ttl=-1", "ttl"),
            ("udpm://239.255.76.67:7667?ttl", "KEY=VALUE"),
            ("udpm://239.255.76.67:7667?=1", "KEY=VALUE"),
            ("udpm://239.255.76.67:7667?ttl=0&ttl=1", "twice"),
            ("udpm://239.255.76.67:7667?recv_buf_size=0", "recv_buf_size"),
            ("udpm://239.255.76.67:7667?tll=0", "unknown udpm option"),
            ("udpm://239.255.76.67:7667?" + "x" * 2000, "longer than"),
        ]:
            with self.subTest(url=url):
                with self.assertRaisesRegex(ValueError, why):
                    sub.parse_url(url)


class GeneratedTypesTest(unittest.TestCase):
    def test_need_no_lcm_module(self):
        self.assertNotIn("lcm", sys.modules)
        for t in sub.TYPES:
            with open(sys.modules[t.__module__].__file__) as f:
                self.assertNotRegex(f.read(), r"^\s*(import|from)\s+lcm\b")

    def test_round_trip(self):
        p = pose()
        q = lcmt_pose.decode(p.encode())
        self.assertEqual(q.position_m, (0.01, -0.02, 0.3))
        self.assertIs(edgetrack.lcmt_pose, lcmt_pose)


class PacketTest(unittest.TestCase):
    def test_short_packet(self):
        payload = pose().encode()
        got = sub.parse_packet(short(b"EDGETRACK_POSE", payload, sequence=0xFFFFFFFF))
        self.assertEqual(got, sub.ShortPacket(0xFFFFFFFF, "EDGETRACK_POSE", payload))

    def test_accepts_memoryview(self):
        data = short(b"A", b"xyz")
        self.assertEqual(sub.parse_packet(memoryview(bytearray(data))), sub.ShortPacket(1, "A", b"xyz"))

    def test_fragment(self):
        first, second = fragments(b"CH", b"0123456789", 6)
        self.assertEqual(sub.parse_packet(first), sub.FragmentPacket(9, 10, 0, 0, 2, "CH", b"012345"))
        self.assertEqual(sub.parse_packet(second), sub.FragmentPacket(9, 10, 6, 1, 2, None, b"6789"))

    def test_malformed(self):
        good = short(b"EDGETRACK_POSE", pose().encode())
        head = struct.pack(">IIIIHH", sub.MAGIC_FRAGMENT, 1, 10, 0, 0, 1)
        for name, data, why in [
            ("empty", b"", "shorter than"),
            ("3 bytes", good[:3], "shorter than"),
            ("header only", good[:8], "too short"),
            ("header and one byte", good[:9], "too short"),
            ("wrong magic", b"LC01" + good[4:], "magic"),
            ("magic of another protocol", b"\x00\x00\x00\x00" + good[4:], "magic"),
            ("no NUL", struct.pack(">II", sub.MAGIC_SHORT, 1) + b"EDGETRACK_POSE", "not NUL-terminated"),
            ("empty channel", short(b"", b"payload"), "empty channel"),
            ("channel of 64 bytes", short(b"C" * 64, b"payload"), "longer than 63"),
            ("channel of 200 bytes, no NUL", struct.pack(">II", sub.MAGIC_SHORT, 1) + b"C" * 200, "longer than 63"),
            ("channel not UTF-8", short(b"\xff\xfe", b"payload"), "UTF-8"),
            ("datagram too large", good + b"\0" * 70000, "more than"),
            ("fragment header short", head[:19], "too short"),
            ("fragment 0 without channel end", head + b"CH", "not NUL-terminated"),
            ("fragment count 0", struct.pack(">IIIIHH", sub.MAGIC_FRAGMENT, 1, 10, 0, 0, 0) + b"C\0x", "fragment 0 of 0"),
            ("fragment number past count", struct.pack(">IIIIHH", sub.MAGIC_FRAGMENT, 1, 10, 0, 2, 2) + b"x", "fragment 2 of 2"),
            ("fragment beyond message", struct.pack(">IIIIHH", sub.MAGIC_FRAGMENT, 1, 10, 8, 1, 2) + b"xyz", "beyond"),
        ]:
            with self.subTest(name):
                with self.assertRaisesRegex(sub.Malformed, why):
                    sub.parse_packet(data)

    def test_channel_of_63_bytes_is_fine(self):
        self.assertEqual(sub.parse_packet(short(b"C" * 63, b"")).channel, "C" * 63)


class PayloadTest(unittest.TestCase):
    def test_by_fingerprint(self):
        for t in sub.TYPES:
            with self.subTest(t.__name__):
                self.assertIsInstance(sub.decode_payload(t().encode()), t)

    def test_wrong_fingerprint(self):
        with self.assertRaisesRegex(ValueError, "not lcmt_pose's"):
            sub.decode_payload(lcmt_status().encode(), lcmt_pose)
        with self.assertRaisesRegex(ValueError, "none of"):
            sub.decode_payload(b"\x01" * 8 + pose().encode()[8:])

    def test_short_payload(self):
        with self.assertRaisesRegex(ValueError, "too short"):
            sub.decode_payload(pose().encode()[:100], lcmt_pose)
        with self.assertRaisesRegex(ValueError, "none of|too short"):
            sub.decode_payload(b"")


class ReceiverTest(unittest.TestCase):
    def setUp(self):
        self.dut = sub.Receiver()
        self.dut.subscribe("EDGETRACK_POSE", lcmt_pose)

    def test_delivers_decoded(self):
        m = self.dut.feed(short(b"EDGETRACK_POSE", pose(sequence=42).encode(), sequence=3), ("10.0.0.1", 5), 77)
        self.assertEqual((m.channel, m.sequence, m.sender, m.receive_utime), ("EDGETRACK_POSE", 3, ("10.0.0.1", 5), 77))
        self.assertIsInstance(m.value, lcmt_pose)
        self.assertEqual((m.value.sequence, m.value.target_id), (42, 7))
        self.assertEqual(self.dut.stats.messages, 1)

    def test_counts_instead_of_raising(self):
        self.assertIsNone(self.dut.feed(b"LC0"))
        self.assertIsNone(self.dut.feed(b"XXXX" + b"\0" * 20))
        self.assertIsNone(self.dut.feed(struct.pack(">II", sub.MAGIC_SHORT, 1) + b"EDGETRACK_POSE"))
        self.assertIsNone(self.dut.feed(short(b"EDGETRACK_POSE", lcmt_truth().encode())))
        self.assertIsNone(self.dut.feed(short(b"EDGETRACK_POSE", pose().encode()[:-1])))
        self.assertIsNone(self.dut.feed(short(b"OTHER", pose().encode())))
        s = self.dut.stats
        self.assertEqual((s.datagrams, s.malformed, s.undecodable, s.ignored, s.messages), (6, 3, 2, 1, 0))
        self.assertIn("too short", s.last_problem)

    def test_typed_subscription_refuses_other_type(self):
        dut = sub.Receiver()
        dut.subscribe("EDGETRACK_STATUS", lcmt_status)
        self.assertIsNone(dut.feed(short(b"EDGETRACK_STATUS", pose().encode())))
        self.assertEqual(dut.stats.undecodable, 1)
        self.assertIn("not lcmt_status's", dut.stats.last_problem)
        self.assertIsInstance(dut.feed(short(b"EDGETRACK_STATUS", lcmt_status().encode())).value, lcmt_status)

    def test_exact_and_regex(self):
        self.assertIsNone(self.dut.feed(short(b"EDGETRACK_POSE2", pose().encode())))
        self.assertIsNone(self.dut.feed(short(b"XEDGETRACK_POSE", pose().encode())))
        dut = sub.Receiver()
        dut.subscribe("EDGETRACK_(POSE|TRUTH)", regex=True)
        self.assertIsNotNone(dut.feed(short(b"EDGETRACK_TRUTH", lcmt_truth().encode())))
        self.assertIsNone(dut.feed(short(b"EDGETRACK_TRUTHX", lcmt_truth().encode())))
        self.assertEqual(dut.stats.ignored, 1)
        with self.assertRaises(ValueError):
            dut.subscribe("")
        with self.assertRaises(ValueError):
            dut.subscribe("C" * 64)

    def test_reassembles_fragments(self):
        payload = pose(sequence=1234).encode()
        parts = fragments(b"EDGETRACK_POSE", payload, 100)
        self.assertGreater(len(parts), 2)
        for part in parts[:-1]:
            self.assertIsNone(self.dut.feed(part, ("h", 1)))
        m = self.dut.feed(parts[-1], ("h", 1))
        self.assertEqual(m.value.sequence, 1234)
        s = self.dut.stats
        self.assertEqual((s.fragments, s.reassembled, s.messages, s.fragments_dropped), (len(parts), 1, 1, 0))

    def test_fragments_out_of_order_after_the_first(self):
        parts = fragments(b"EDGETRACK_POSE", pose().encode(), 100)
        order = [parts[0]] + parts[:0:-1]
        results = [self.dut.feed(p, ("h", 1)) for p in order]
        self.assertIsNotNone(results[-1])

    def test_fragments_dropped(self):
        parts = fragments(b"EDGETRACK_POSE", pose().encode(), 100)
        # Without its first fragment nothing is reassembled.
        for part in parts[1:]:
            self.assertIsNone(self.dut.feed(part, ("h", 1)))
        self.assertEqual(self.dut.stats.fragments_dropped, len(parts) - 1)
        # A duplicate is dropped, and so is a fragment of another message.
        dut = sub.Receiver()
        dut.subscribe("EDGETRACK_POSE")
        dut.feed(parts[0], ("h", 1))
        dut.feed(parts[1], ("h", 1))
        dut.feed(parts[1], ("h", 1))
        dut.feed(fragments(b"EDGETRACK_POSE", pose().encode(), 100, sequence=10)[2], ("h", 1))
        self.assertEqual(dut.stats.fragments_dropped, 2)
        # A new first fragment abandons the incomplete message (its 2 fragments).
        for part in fragments(b"EDGETRACK_POSE", pose(sequence=8).encode(), 100, sequence=11)[:-1]:
            dut.feed(part, ("h", 1))
        self.assertEqual(dut.stats.fragments_dropped, 4)
        last = fragments(b"EDGETRACK_POSE", pose(sequence=8).encode(), 100, sequence=11)[-1]
        self.assertEqual(dut.feed(last, ("h", 1)).value.sequence, 8)

    def test_senders_reassemble_apart(self):
        a = fragments(b"EDGETRACK_POSE", pose(sequence=1).encode(), 100, sequence=1)
        b = fragments(b"EDGETRACK_POSE", pose(sequence=2).encode(), 100, sequence=1)
        got = []
        for pa, pb in zip(a, b):
            got += [self.dut.feed(pa, ("a", 1)), self.dut.feed(pb, ("b", 1))]
        self.assertEqual([m.value.sequence for m in got if m], [1, 2])

    def test_bounds(self):
        dut = sub.Receiver(max_message_size=500, max_partial=2)
        dut.subscribe("EDGETRACK_POSE")
        parts = fragments(b"EDGETRACK_POSE", pose().encode(), 100)
        self.assertIsNone(dut.feed(parts[0], ("h", 1)))
        self.assertIn("more than 500", dut.stats.last_problem)
        dut = sub.Receiver(max_partial=2)
        dut.subscribe("EDGETRACK_POSE")
        for sender in ("a", "b", "c"):
            dut.feed(parts[0], (sender, 1))
        self.assertEqual(len(dut._partial), 2)
        self.assertEqual(dut.stats.fragments_dropped, 1)
        # Nobody subscribed: not reassembled at all.
        dut.feed(fragments(b"OTHER", pose().encode(), 100)[0], ("d", 1))
        self.assertEqual(dut.stats.fragments_dropped, 2)

    def test_random_datagrams_never_raise(self):
        rng = random.Random(1)
        good = short(b"EDGETRACK_POSE", pose().encode())
        frag = fragments(b"EDGETRACK_POSE", pose().encode(), 100)
        for i in range(3000):
            kind = i % 3
            if kind == 0:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
            else:
                data = bytearray(good if kind == 1 else rng.choice(frag))
                for _ in range(rng.randrange(1, 4)):
                    data[rng.randrange(len(data))] = rng.randrange(256)
                data = bytes(data[:rng.randrange(len(data) + 1)])
            self.dut.feed(data, ("h", rng.randrange(3)))
        s = self.dut.stats
        self.assertEqual(s.datagrams, 3000)
        # A reassembled message counts once more, as a message or undecodable.
        self.assertEqual(s.malformed + s.undecodable + s.ignored + s.messages + s.fragments,
                         3000 + s.reassembled)


if __name__ == "__main__":
    unittest.main()
