# SPDX-License-Identifier: Apache-2.0
"""An LCM subscriber in pure Python (standard library only) for edgetrack's channels.

Debian 12 packages no Python module for LCM; this one receives LCM's UDP multicast (udpm://)
itself and decodes edgetrack's messages with the classes lcm-gen generated:

    from edgetrack.subscriber import Subscriber

    with Subscriber() as sub:                 # $LCM_DEFAULT_URL, else DEFAULT_URL
        sub.subscribe("EDGETRACK_POSE")       # exact name; regex=True for a pattern
        while True:
            msg = sub.receive(timeout=1.0)    # a Message, or None after 1 s without one
            if msg is not None:
                print(msg.channel, msg.value.target_id, msg.value.position_m)

What arrives is untrusted: every datagram is checked against LCM's wire format and bounded
(datagram size, channel name length, reassembled message size, number of senders), and whatever
does not fit is counted in Subscriber.stats, never raised. Only receiving is implemented; to
publish, use the daemon or a language with an LCM binding.

LCM's wire format (lcm_udpm.c), all integers big-endian:
  small message, one datagram:  uint32 magic 0x4c433032 ("LC02"), uint32 sequence,
                                channel name NUL-terminated, payload
  fragment of a larger message: uint32 magic 0x4c433033 ("LC03"), uint32 sequence,
                                uint32 payload size, uint32 offset of this fragment's data in the
                                payload, uint16 fragment number, uint16 fragment count; fragment
                                0 has the channel name NUL-terminated before its data
A payload is the message's 8-byte type fingerprint followed by its fields; the generated
decode() refuses a payload whose fingerprint is not its type's.
"""

import ipaddress
import os
import re
import select
import socket
import struct
import time
from typing import Dict, List, NamedTuple, Optional, Tuple

from .lcmt_pose import lcmt_pose
from .lcmt_status import lcmt_status
from .lcmt_truth import lcmt_truth

__all__ = [
    "DEFAULT_URL", "MAGIC_SHORT", "MAGIC_FRAGMENT", "MAX_CHANNEL_LENGTH", "MAX_DATAGRAM_SIZE",
    "TYPES", "LcmUrl", "Malformed", "ShortPacket", "FragmentPacket", "Message", "Stats",
    "parse_url", "parse_packet", "decode_payload", "Receiver", "Subscriber",
]

# The daemon's default ([lcm] url); LCM's own default is the same group and port, and ttl 0.
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
DEFAULT_ADDRESS = "239.255.76.67"
DEFAULT_PORT = 7667

MAGIC_SHORT = 0x4C433032  # "LC02"
MAGIC_FRAGMENT = 0x4C433033  # "LC03"
SHORT_HEADER = struct.Struct(">II")
FRAGMENT_HEADER = struct.Struct(">IIIIHH")
# LCM refuses longer channel names (LCM_MAX_CHANNEL_NAME_LENGTH).
MAX_CHANNEL_LENGTH = 63
# The largest UDP payload over IPv4; a larger datagram cannot arrive whole.
MAX_DATAGRAM_SIZE = 65507
# Reassembled messages larger than this are dropped (edgetrack's are under 1 KiB).
DEFAULT_MAX_MESSAGE_SIZE = 1 << 20
# Senders whose fragmented message is being reassembled at once; the oldest is dropped beyond.
DEFAULT_MAX_PARTIAL = 16

# The generated types this module decodes, by their packed fingerprint.
TYPES = (lcmt_pose, lcmt_status, lcmt_truth)
_BY_FINGERPRINT = {t._get_packed_fingerprint(): t for t in TYPES}


class LcmUrl(NamedTuple):
    """A parsed udpm:// URL: multicast group, UDP port and the two options LCM knows."""
    address: str
    port: int
    ttl: int = 0
    recv_buf_size: Optional[int] = None  # bytes of socket receive buffer; None: the system's


class Malformed(ValueError):
    """A datagram that is not an LCM packet (what is wrong is the message)."""


class ShortPacket(NamedTuple):
    """A whole message in one datagram."""
    sequence: int
    channel: str
    payload: bytes


class FragmentPacket(NamedTuple):
    """One fragment of a message; channel is set on fragment 0 only (None on the others)."""
    sequence: int
    message_size: int
    offset: int
    number: int
    count: int
    channel: Optional[str]
    data: bytes


class Message(NamedTuple):
    """A decoded message: value is an lcmt_pose, lcmt_status or lcmt_truth."""
    channel: str
    value: object
    sequence: int  # the publisher's LCM packet counter (one counter over all its channels)
    sender: Tuple[str, int]  # (IPv4 address, UDP port) of the publishing socket
    receive_utime: int  # microseconds, CLOCK_MONOTONIC of this host, when the datagram was read


class Stats:
    """Counters since the receiver was made. Every datagram read counts in datagrams and in one
    of malformed, fragments, or (a whole message) messages, ignored or undecodable; a fragmented
    message, once reassembled, counts in reassembled and in messages or undecodable."""

    __slots__ = ("datagrams", "messages", "ignored", "malformed", "undecodable", "fragments",
                 "reassembled", "fragments_dropped", "last_problem")

    def __init__(self):
        self.datagrams = 0  # datagrams read
        self.messages = 0  # messages decoded and returned
        self.ignored = 0  # well-formed messages on channels nobody subscribed
        self.malformed = 0  # datagrams that are not LCM packets (short, magic, channel name...)
        self.undecodable = 0  # messages whose payload does not decode (fingerprint, length)
        self.fragments = 0  # fragment datagrams read (their messages count once reassembled)
        self.reassembled = 0  # fragmented messages completed
        self.fragments_dropped = 0  # fragments discarded: out of order, duplicate, too large
        self.last_problem = ""  # what was wrong with the last malformed or undecodable one

    def as_dict(self):
        return {name: getattr(self, name) for name in self.__slots__}

    def __repr__(self):
        return "Stats(%s)" % ", ".join("%s=%r" % kv for kv in self.as_dict().items())


def _integer(text, lo, hi, what):
    if not re.fullmatch(r"[0-9]+", text) or not lo <= int(text) <= hi:
        raise ValueError("%s must be an integer in %d..%d, got %r" % (what, lo, hi, text))
    return int(text)


def parse_url(url=None):
    """Parses an LCM URL of the udpm provider into an LcmUrl.

    url None or empty: $LCM_DEFAULT_URL if set and not empty, else DEFAULT_URL (as LCM does).
    The group must be an IPv4 multicast address; the port defaults to 7667 and the group, when the
    network part is empty, to 239.255.76.67. Options: ttl (0..255) and recv_buf_size (bytes),
    separated by & (or ,). Raises ValueError, naming what is wrong, for anything else, including
    other providers (memq://, file://, tcpq://), which this module cannot receive from.
    """
    if not url:
        url = os.environ.get("LCM_DEFAULT_URL") or DEFAULT_URL
    if len(url) > 1024:
        raise ValueError("LCM URL longer than 1024 characters")
    provider, sep, rest = url.partition("://")
    if not sep:
        raise ValueError("LCM URL %r must look like udpm://GROUP:PORT?ttl=0" % url)
    if provider != "udpm":
        raise ValueError("LCM URL %r: only udpm:// can be received without LCM, not %s://"
                         % (url, provider))
    network, _, query = rest.partition("?")
    host, colon, port_text = network.partition(":")
    address = host or DEFAULT_ADDRESS
    port = _integer(port_text, 1, 65535, "port") if colon else DEFAULT_PORT
    try:
        group = ipaddress.IPv4Address(address)
    except ValueError:
        group = None
    if group is None or not group.is_multicast:
        raise ValueError("LCM URL %r: %r is not an IPv4 multicast address (224.0.0.0 to "
                         "239.255.255.255, e.g. 239.255.76.67)" % (url, address))
    options = {}
    for item in re.split(r"[&,]", query) if query else []:
        key, equals, value = item.partition("=")
        if not key or not equals:
            raise ValueError("LCM URL %r: option %r must be KEY=VALUE" % (url, item))
        if key in options:
            raise ValueError("LCM URL %r: option %r given twice" % (url, key))
        if key == "ttl":
            options[key] = _integer(value, 0, 255, "ttl")
        elif key == "recv_buf_size":
            options[key] = _integer(value, 1, 2**31 - 1, "recv_buf_size")
        else:
            raise ValueError("LCM URL %r: unknown udpm option %r (known: ttl, recv_buf_size)"
                             % (url, key))
    return LcmUrl(str(group), port, options.get("ttl", 0), options.get("recv_buf_size"))


def _channel(data, start, end):
    """The NUL-terminated channel name in data[start:end] and the index after its NUL."""
    nul = data.find(b"\0", start, min(end, start + MAX_CHANNEL_LENGTH + 1))
    if nul < 0:
        if end - start > MAX_CHANNEL_LENGTH:
            raise Malformed("channel name longer than %d bytes" % MAX_CHANNEL_LENGTH)
        raise Malformed("channel name not NUL-terminated")
    if nul == start:
        raise Malformed("empty channel name")
    try:
        name = bytes(data[start:nul]).decode("utf-8")
    except UnicodeDecodeError:
        raise Malformed("channel name is not UTF-8") from None
    return name, nul + 1


def parse_packet(data):
    """Parses one datagram into a ShortPacket or a FragmentPacket; raises Malformed.

    data: bytes-like. Only the structure is checked here; the payload is decode_payload's.
    """
    data = bytes(data)
    if len(data) > MAX_DATAGRAM_SIZE:
        raise Malformed("datagram of %d bytes, more than %d" % (len(data), MAX_DATAGRAM_SIZE))
    if len(data) < 4:
        raise Malformed("datagram of %d bytes, shorter than LCM's magic" % len(data))
    (magic,) = struct.unpack_from(">I", data)
    if magic == MAGIC_SHORT:
        if len(data) < SHORT_HEADER.size + 2:
            raise Malformed("datagram of %d bytes, too short for an LC02 packet" % len(data))
        _, sequence = SHORT_HEADER.unpack_from(data)
        channel, start = _channel(data, SHORT_HEADER.size, len(data))
        return ShortPacket(sequence, channel, bytes(data[start:]))
    if magic == MAGIC_FRAGMENT:
        if len(data) < FRAGMENT_HEADER.size:
            raise Malformed("datagram of %d bytes, too short for an LC03 fragment" % len(data))
        _, sequence, size, offset, number, count = FRAGMENT_HEADER.unpack_from(data)
        start = FRAGMENT_HEADER.size
        channel = None
        if number == 0:
            channel, start = _channel(data, start, len(data))
        if count == 0 or number >= count:
            raise Malformed("fragment %d of %d" % (number, count))
        if offset + (len(data) - start) > size:
            raise Malformed("fragment data %d..%d beyond the message's %d bytes"
                            % (offset, offset + len(data) - start, size))
        return FragmentPacket(sequence, size, offset, number, count, channel, bytes(data[start:]))
    raise Malformed("magic 0x%08x is neither LC02 nor LC03" % magic)


def decode_payload(payload, msg_type=None):
    """Decodes an LCM payload as msg_type, or, with None, as whichever of TYPES its fingerprint
    names. Raises ValueError when the fingerprint is not the type's or the payload is short."""
    if msg_type is None:
        msg_type = _BY_FINGERPRINT.get(bytes(payload[:8]))
        if msg_type is None:
            raise ValueError("fingerprint %s is none of %s" % (
                bytes(payload[:8]).hex(), ", ".join(t.__name__ for t in TYPES)))
    try:
        return msg_type.decode(bytes(payload))
    except struct.error:
        raise ValueError("payload of %d bytes too short for %s"
                         % (len(payload), msg_type.__name__)) from None
    except ValueError:
        raise ValueError("fingerprint %s is not %s's"
                         % (bytes(payload[:8]).hex(), msg_type.__name__)) from None


class _Subscription(NamedTuple):
    channel: str
    pattern: Optional[re.Pattern]
    msg_type: Optional[type]

    def matches(self, channel):
        if self.pattern is None:
            return channel == self.channel
        return self.pattern.fullmatch(channel) is not None


class _Partial:
    """A fragmented message being reassembled: one per sender, as in LCM."""
    __slots__ = ("sequence", "channel", "buffer", "count", "seen")

    def __init__(self, packet):
        self.sequence = packet.sequence
        self.channel = packet.channel
        self.buffer = bytearray(packet.message_size)
        self.count = packet.count
        self.seen = set()


class Receiver:
    """Turns datagrams into Messages, with no socket: feed() it what arrives.

    Subscriber wraps one around its socket; tests feed it hand-made packets.
    """

    def __init__(self, max_message_size=DEFAULT_MAX_MESSAGE_SIZE, max_partial=DEFAULT_MAX_PARTIAL):
        self.stats = Stats()
        self._subscriptions: List[_Subscription] = []
        self._partial: Dict[Tuple[str, int], _Partial] = {}
        self._max_message_size = max_message_size
        self._max_partial = max_partial

    def subscribe(self, channel, msg_type=None, *, regex=False):
        """Delivers messages on channel: its exact name, or with regex=True a regular expression
        the whole name must match (as in LCM's subscribe). msg_type: the generated class to decode
        with (lcmt_pose...); None decodes any of TYPES by its fingerprint. A channel that matches
        several subscriptions is decoded by the first."""
        if not isinstance(channel, str) or not channel:
            raise ValueError("channel must be a non-empty string")
        if not regex and len(channel.encode("utf-8")) > MAX_CHANNEL_LENGTH:
            raise ValueError("channel name longer than %d bytes" % MAX_CHANNEL_LENGTH)
        pattern = re.compile(channel) if regex else None
        self._subscriptions.append(_Subscription(channel, pattern, msg_type))

    def _problem(self, counter, why):
        setattr(self.stats, counter, getattr(self.stats, counter) + 1)
        self.stats.last_problem = why

    def _deliver(self, channel, payload, sequence, sender, receive_utime):
        for s in self._subscriptions:
            if s.matches(channel):
                try:
                    value = decode_payload(payload, s.msg_type)
                except ValueError as e:
                    self._problem("undecodable", "%s: %s" % (channel, e))
                    return None
                self.stats.messages += 1
                return Message(channel, value, sequence, sender, receive_utime)
        self.stats.ignored += 1
        return None

    def feed(self, data, sender=("", 0), receive_utime=None):
        """Processes one datagram; returns the Message it completes, or None (counted in stats)."""
        if receive_utime is None:
            receive_utime = time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000
        self.stats.datagrams += 1
        try:
            packet = parse_packet(data)
        except Malformed as e:
            self._problem("malformed", str(e))
            return None
        if isinstance(packet, ShortPacket):
            return self._deliver(packet.channel, packet.payload, packet.sequence, sender,
                                 receive_utime)
        self.stats.fragments += 1
        return self._fragment(packet, sender, receive_utime)

    def _fragment(self, f, sender, receive_utime):
        partial = self._partial.get(sender)
        if f.number == 0:
            if partial is not None:  # a new message before the last one completed
                self.stats.fragments_dropped += len(partial.seen)
                del self._partial[sender]
            if f.message_size > self._max_message_size:
                self._problem("fragments_dropped", "fragmented message of %d bytes, more than %d"
                              % (f.message_size, self._max_message_size))
                return None
            if not any(s.matches(f.channel) for s in self._subscriptions):
                self.stats.fragments_dropped += 1  # not reassembled for nobody
                return None
            if len(self._partial) >= self._max_partial:
                oldest = next(iter(self._partial))
                self.stats.fragments_dropped += len(self._partial.pop(oldest).seen)
            partial = self._partial[sender] = _Partial(f)
        elif (partial is None or partial.sequence != f.sequence or partial.count != f.count
              or len(partial.buffer) != f.message_size or f.number in partial.seen):
            self.stats.fragments_dropped += 1
            return None
        partial.buffer[f.offset:f.offset + len(f.data)] = f.data
        partial.seen.add(f.number)
        if len(partial.seen) < partial.count:
            return None
        del self._partial[sender]
        self.stats.reassembled += 1
        return self._deliver(partial.channel, bytes(partial.buffer), partial.sequence, sender,
                             receive_utime)


class Subscriber(Receiver):
    """Receives LCM's UDP multicast (the udpm provider) and returns decoded messages.

    url: an LCM URL string (see parse_url; None: $LCM_DEFAULT_URL, else DEFAULT_URL) or an
    LcmUrl. The socket joins the group on every interface the system picks (INADDR_ANY), like
    LCM's, and is bound to the group's address, so it receives that group's datagrams only. It
    is closed by close() or at the end of a with block.
    """

    def __init__(self, url=None, **receiver_options):
        super().__init__(**receiver_options)
        self.url = url if isinstance(url, LcmUrl) else parse_url(url)
        self._buffer = bytearray(MAX_DATAGRAM_SIZE + 1)
        self._view = memoryview(self._buffer)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        try:
            # Several subscribers (and LCM's own, which sets SO_REUSEADDR too) share the port.
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if self.url.recv_buf_size is not None:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.url.recv_buf_size)
            sock.bind((self.url.address, self.url.port))
            membership = socket.inet_aton(self.url.address) + socket.inet_aton("0.0.0.0")
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
            sock.setblocking(False)
        except BaseException:
            sock.close()
            raise
        self._sock = sock

    def fileno(self):
        """The socket's descriptor, for select() or a selector beside other inputs."""
        return self._sock.fileno()

    def close(self):
        self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def receive(self, timeout=None):
        """The next message on a subscribed channel, or None when timeout seconds pass without
        one (timeout None waits for ever; 0 returns at once when nothing is queued)."""
        deadline = None if timeout is None else time.monotonic() + max(timeout, 0.0)
        while True:
            try:
                n, _, flags, sender = self._sock.recvmsg_into([self._view])
            except BlockingIOError:
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return None
                select.select([self._sock], [], [], remaining)
                continue
            except InterruptedError:
                continue
            if flags & socket.MSG_TRUNC or n > MAX_DATAGRAM_SIZE:
                self.stats.datagrams += 1
                self._problem("malformed", "datagram larger than %d bytes" % MAX_DATAGRAM_SIZE)
                continue
            message = self.feed(self._view[:n], sender)
            if message is not None:
                return message
