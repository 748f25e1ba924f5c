// SPDX-License-Identifier: Apache-2.0
// UdpmReassembler and UdpmReceiver (see udpm_receiver.h).
#include "transport/udpm_receiver.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <new>
#include <string_view>
#include <utility>

#include "transport/lcm_url.h"

namespace edgetrack {
namespace {

uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}
uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

// The channel name at data[0..size): its length (without the NUL), or -1 if it is empty, longer
// than liblcm allows, or not NUL-terminated within the datagram.
int channelLength(const uint8_t* data, std::size_t size) {
  const std::size_t limit = std::min(size, udpm::kMaxChannelLength + 1);
  const void* nul = std::memchr(data, '\0', limit);
  if (nul == nullptr) return -1;
  const auto n = static_cast<const uint8_t*>(nul) - data;
  return n > 0 ? static_cast<int>(n) : -1;
}

// Microseconds of CLOCK_REALTIME, liblcm's receive stamp (read here so that the fuser client's
// library needs nothing of common/).
int64_t realtimeUtime() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t{ts.tv_sec} * 1'000'000 + ts.tv_nsec / 1000;
}

}  // namespace

UdpmReassembler::UdpmReassembler(UdpmLimits limits) : limits_(limits) {
  if (limits_.maxPartial == 0) limits_.maxPartial = 1;
  partials_.resize(limits_.maxPartial);
  for (Partial& p : partials_) p.buffer.resize(limits_.maxMessageSize);
}

UdpmReassembler::~UdpmReassembler() {
  for (auto& s : subscriptions_) regfree(&s->regex);
}

int UdpmReassembler::subscribe(const std::string& channel, MessageSource::RawHandler handler) {
  if (channel.empty() || !handler) return -EINVAL;
  auto sub = std::unique_ptr<Subscription>(new (std::nothrow) Subscription{});
  if (!sub) return -ENOMEM;
  // liblcm's own matching: the expression anchored at both ends, POSIX extended.
  const std::string anchored = "^" + channel + "$";
  if (regcomp(&sub->regex, anchored.c_str(), REG_EXTENDED | REG_NOSUB) != 0) return -EINVAL;
  sub->handler = std::move(handler);
  subscriptions_.push_back(std::move(sub));
  return 0;
}

void UdpmReassembler::malformed(const char* why) {
  ++stats_.malformed;
  lastProblem_ = why;
}

bool UdpmReassembler::subscribed(const char* channel) const {
  for (const auto& s : subscriptions_) {
    if (regexec(&s->regex, channel, 0, nullptr, 0) == 0) return true;
  }
  return false;
}

void UdpmReassembler::dispatch(const char* channel, const uint8_t* data, std::size_t size,
                               int64_t recvUtime) {
  bool handled = false;
  for (const auto& s : subscriptions_) {
    if (regexec(&s->regex, channel, 0, nullptr, 0) != 0) continue;
    s->handler(channel, data, size, recvUtime);
    handled = true;
  }
  if (handled) {
    ++stats_.messages;
  } else {
    ++stats_.ignored;
  }
}

void UdpmReassembler::feed(const uint8_t* data, std::size_t size, uint32_t senderAddress,
                           uint16_t senderPort, int64_t recvUtime) {
  ++stats_.datagrams;
  ++fed_;
  currentSender_ = (uint64_t{ntohl(senderAddress)} << 16) | ntohs(senderPort);
  if (data == nullptr || size < 4) return malformed("datagram shorter than LCM's magic");
  if (size > udpm::kMaxDatagramSize) return malformed("datagram larger than UDP allows");
  const uint32_t magic = be32(data);
  if (magic == udpm::kMagicShort) {
    if (size < udpm::kShortHeaderSize + 2) return malformed("LC02 packet shorter than its header");
    const uint8_t* name = data + udpm::kShortHeaderSize;
    const std::size_t rest = size - udpm::kShortHeaderSize;
    const int n = channelLength(name, rest);
    if (n < 0) return malformed("LC02 channel name empty, too long or not NUL-terminated");
    const auto* channel = reinterpret_cast<const char*>(name);
    const std::size_t start = static_cast<std::size_t>(n) + 1;
    return dispatch(channel, name + start, rest - start, recvUtime);
  }
  if (magic == udpm::kMagicFragment)
    return onFragment(data, size, senderAddress, senderPort, recvUtime);
  malformed("magic is neither LC02 nor LC03");
}

void UdpmReassembler::onFragment(const uint8_t* data, std::size_t size, uint32_t address,
                                 uint16_t port, int64_t recvUtime) {
  if (size < udpm::kFragmentHeaderSize) return malformed("LC03 fragment shorter than its header");
  const uint32_t sequence = be32(data + 4);
  const uint32_t messageSize = be32(data + 8);
  const uint32_t offset = be32(data + 12);
  const uint16_t number = be16(data + 16);
  const uint16_t count = be16(data + 18);
  if (count == 0 || number >= count) return malformed("LC03 fragment number not below its count");
  if (count > kMaxFragments) return malformed("LC03 fragment count above the receiver's limit");
  if (messageSize == 0) return malformed("LC03 fragment of an empty message");
  std::size_t start = udpm::kFragmentHeaderSize;
  int channelLen = 0;
  if (number == 0) {
    channelLen = channelLength(data + start, size - start);
    if (channelLen < 0) return malformed("LC03 channel name empty, too long or not NUL-terminated");
    start += static_cast<std::size_t>(channelLen) + 1;
  }
  // 64-bit arithmetic: offset + length must not wrap past 2^32 into a "small" end.
  const uint64_t length = size - start;
  if (uint64_t{offset} + length > uint64_t{messageSize}) {
    return malformed("LC03 fragment data beyond the message's size");
  }
  Partial* slot = nullptr;
  for (Partial& p : partials_) {
    if (p.active && p.address == address && p.port == port) slot = &p;
  }
  if (number == 0) {
    // A new message from this sender abandons the one before it (as liblcm does).
    if (slot != nullptr) {
      stats_.fragmentsDropped += slot->received;
      slot->active = false;
    }
    if (messageSize > limits_.maxMessageSize) {
      ++stats_.oversized;
      lastProblem_ = "LC03 message larger than the receiver accepts";
      return;
    }
    const auto* channel = reinterpret_cast<const char*>(data + udpm::kFragmentHeaderSize);
    if (!subscribed(channel)) {
      ++stats_.ignored;
      return;
    }
    if (slot == nullptr) {
      slot = &partials_[0];
      for (Partial& p : partials_) {
        if (!p.active) {
          slot = &p;
          break;
        }
        if (p.age < slot->age) slot = &p;
      }
      if (slot->active) stats_.fragmentsDropped += slot->received;
    }
    slot->active = true;
    slot->address = address;
    slot->port = port;
    slot->sequence = sequence;
    slot->size = messageSize;
    slot->count = count;
    slot->received = 0;
    slot->bytes = 0;
    slot->age = fed_;
    std::memcpy(slot->channel, channel, static_cast<std::size_t>(channelLen) + 1);
  } else if (slot == nullptr || slot->sequence != sequence || slot->count != count ||
             slot->size != messageSize || number != slot->received || offset != slot->bytes) {
    // liblcm sends a message's fragments in order, each starting where the one before ended:
    // anything else (a duplicate, a reordered or overlapping fragment) would leave a gap, so the
    // message is abandoned rather than delivered with bytes nobody sent.
    if (slot != nullptr && slot->sequence == sequence) {
      stats_.fragmentsDropped += slot->received;
      slot->active = false;
    }
    ++stats_.fragmentsDropped;
    lastProblem_ = "LC03 fragment out of order, duplicate, or of no message being reassembled";
    return;
  }
  if (number == 0 && offset != 0) {
    slot->active = false;
    ++stats_.fragmentsDropped;
    lastProblem_ = "LC03 first fragment not at offset 0";
    return;
  }
  std::memcpy(slot->buffer.data() + offset, data + start, length);
  ++slot->received;
  slot->bytes += length;
  if (slot->received < slot->count) return;
  slot->active = false;
  if (slot->bytes != slot->size) {
    stats_.fragmentsDropped += slot->received;
    lastProblem_ = "LC03 fragments do not add up to the message's size";
    return;
  }
  ++stats_.reassembled;
  dispatch(slot->channel, slot->buffer.data(), slot->size, recvUtime);
}

std::unique_ptr<UdpmReceiver> UdpmReceiver::create(const std::string& url, std::string* error,
                                                   UdpmLimits limits) {
  const auto fail = [error](std::string why) -> std::unique_ptr<UdpmReceiver> {
    if (error) *error = std::move(why);
    return nullptr;
  };
  if (const std::string why = lcmUrlProblem(url, LcmUrlUse::kSubscribe); !why.empty()) {
    return fail(why);
  }
  constexpr std::string_view kPrefix = "udpm://";
  if (std::string_view(url).substr(0, kPrefix.size()) != kPrefix) {
    return fail("'" + url + "' is not a udpm:// URL");
  }
  // The grammar is checked above; here only the parts are taken apart.
  std::string_view rest = std::string_view(url).substr(kPrefix.size());
  const std::size_t q = rest.find('?');
  std::string_view network = rest.substr(0, q);
  std::string_view options = q == std::string_view::npos ? std::string_view() : rest.substr(q + 1);
  std::string group = "239.255.76.67";
  int port = 7667;
  if (!network.empty()) {
    const std::size_t colon = network.find(':');
    group = std::string(network.substr(0, colon));
    if (colon != std::string_view::npos) {
      const std::string_view p = network.substr(colon + 1);
      std::from_chars(p.data(), p.data() + p.size(), port);
    }
  }
  int recvBufSize = 0;
  while (!options.empty()) {
    const std::size_t sep = options.find_first_of("&,");
    const std::string_view item = options.substr(0, sep);
    options = sep == std::string_view::npos ? std::string_view() : options.substr(sep + 1);
    constexpr std::string_view kRecvBuf = "recv_buf_size=";
    if (item.substr(0, kRecvBuf.size()) == kRecvBuf) {
      const std::string_view v = item.substr(kRecvBuf.size());
      std::from_chars(v.data(), v.data() + v.size(), recvBufSize);
    }
  }
  in_addr groupAddress{};
  if (inet_pton(AF_INET, group.c_str(), &groupAddress) != 1) return fail("bad group " + group);

  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, IPPROTO_UDP);
  if (fd < 0) return fail(std::string("socket: ") + std::strerror(errno));
  auto receiver = std::unique_ptr<UdpmReceiver>(new (std::nothrow) UdpmReceiver(fd, limits));
  if (!receiver) {
    close(fd);
    return fail("out of memory");
  }
  const auto sysFail = [&](const char* what) {
    return fail(std::string(what) + " for " + url + ": " + std::strerror(errno) +
                " (for udpm:// the multicast group must be routable, e.g. 'ip route add "
                "224.0.0.0/4 dev lo' in a private network namespace)");
  };
  // Other subscribers on this host (liblcm's sets SO_REUSEADDR too) share the port.
  const int one = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) < 0)
    return sysFail("SO_REUSEADDR");
  if (recvBufSize > 0 &&
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &recvBufSize, sizeof(recvBufSize)) < 0) {
    return sysFail("SO_RCVBUF");
  }
  // Bound to the group's address, and with IP_MULTICAST_ALL off, the socket gets this group's
  // datagrams only, not those of every group another socket of the host joined.
  sockaddr_in bindAddress{};
  bindAddress.sin_family = AF_INET;
  bindAddress.sin_port = htons(static_cast<uint16_t>(port));
  bindAddress.sin_addr = groupAddress;
  if (bind(fd, reinterpret_cast<const sockaddr*>(&bindAddress), sizeof(bindAddress)) < 0) {
    return sysFail("bind");
  }
  const int zero = 0;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof(zero));
  ip_mreq membership{};
  membership.imr_multiaddr = groupAddress;
  membership.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof(membership)) < 0) {
    return sysFail("joining the multicast group");
  }
  return receiver;
}

UdpmReceiver::UdpmReceiver(int fd, UdpmLimits limits) : fd_(fd), reassembler_(limits) {}

UdpmReceiver::~UdpmReceiver() {
  if (fd_ >= 0) close(fd_);
}

int UdpmReceiver::subscribeRaw(const std::string& channel, RawHandler handler) {
  return reassembler_.subscribe(channel, std::move(handler));
}

int UdpmReceiver::handleTimeout(int timeoutMs) {
  pollfd p{fd_, POLLIN, 0};
  const int n = poll(&p, 1, timeoutMs < 0 ? -1 : timeoutMs);
  if (n < 0) return -errno;
  if (n == 0) return 0;
  sockaddr_in from{};
  socklen_t fromLength = sizeof(from);
  // MSG_TRUNC: the datagram's real length, so one larger than the buffer is refused, not cut.
  const ssize_t got = recvfrom(fd_, buffer_.data(), buffer_.size(), MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&from), &fromLength);
  if (got < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? 0 : -errno;
  const auto size = static_cast<std::size_t>(got);
  reassembler_.feed(buffer_.data(), size > buffer_.size() ? udpm::kMaxDatagramSize + 1 : size,
                    from.sin_addr.s_addr, from.sin_port, realtimeUtime());
  return 1;
}

}  // namespace edgetrack
