// SPDX-License-Identifier: Apache-2.0
// LCM URL validation (see lcm_url.h).
#include "transport/lcm_url.h"

#include <arpa/inet.h>

#include <charconv>
#include <cstdint>
#include <set>
#include <vector>

#include <fmt/format.h>

namespace edgetrack {
namespace {

struct Option {
  std::string_view key;
  std::string_view value;
};

bool parseInteger(std::string_view text, int64_t lo, int64_t hi, int64_t* out) {
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size() || v < lo || v > hi) return false;
  *out = v;
  return true;
}

// "HOST:PORT" or "HOST": the port, when there is one, must be 1..65535 in decimal.
std::string splitPort(std::string_view network, std::string_view* host) {
  const std::size_t colon = network.find(':');
  *host = network.substr(0, colon);
  if (colon == std::string_view::npos) return "";
  int64_t port = 0;
  if (!parseInteger(network.substr(colon + 1), 1, 65535, &port)) {
    return fmt::format("port \"{}\" must be an integer in 1..65535", network.substr(colon + 1));
  }
  return "";
}

std::string checkUdpm(std::string_view network, const std::vector<Option>& options) {
  if (!network.empty()) {
    std::string_view host;
    if (std::string why = splitPort(network, &host); !why.empty()) return why;
    in_addr address{};
    // inet_pton, unlike LCM's inet_aton, refuses the short forms ("239.1") nobody means.
    if (inet_pton(AF_INET, std::string(host).c_str(), &address) != 1 ||
        (ntohl(address.s_addr) >> 28) != 0xE) {
      return fmt::format(
          "\"{}\" is not an IPv4 multicast address (224.0.0.0 to 239.255.255.255, e.g. "
          "239.255.76.67)",
          host);
    }
  }
  for (const Option& o : options) {
    int64_t v = 0;
    if (o.key == "ttl") {
      if (!parseInteger(o.value, 0, 255, &v)) {
        return fmt::format(
            "ttl must be an integer in 0..255 (0: this host only, 1: the local "
            "link), got \"{}\"",
            o.value);
      }
    } else if (o.key == "recv_buf_size") {
      if (!parseInteger(o.value, 1, INT32_MAX, &v)) {
        return fmt::format("recv_buf_size must be a positive number of bytes, got \"{}\"", o.value);
      }
    } else {
      return fmt::format("unknown udpm option \"{}\" (known: ttl, recv_buf_size)", o.key);
    }
  }
  return "";
}

std::string checkTcpq(std::string_view network, const std::vector<Option>& options) {
  if (!options.empty()) return fmt::format("tcpq takes no options, got \"{}\"", options[0].key);
  std::string_view host;
  return splitPort(network, &host);
}

std::string checkFile(std::string_view network, const std::vector<Option>& options, LcmUrlUse use) {
  if (network.empty())
    return "file:// needs a file name, e.g. file:///var/log/edgetrack.lcm?mode=w";
  std::string_view mode = "r";  // LCM's default
  for (const Option& o : options) {
    if (o.key == "mode") {
      if (o.value != "r" && o.value != "w" && o.value != "a") {
        return fmt::format("mode must be r, w or a, got \"{}\"", o.value);
      }
      mode = o.value;
    } else if (o.key == "speed") {
      double speed = 0;
      const auto [end, ec] =
          std::from_chars(o.value.data(), o.value.data() + o.value.size(), speed);
      if (ec != std::errc{} || end != o.value.data() + o.value.size()) {
        return fmt::format("speed must be a number, got \"{}\"", o.value);
      }
    } else if (o.key == "start_timestamp") {
      int64_t v = 0;
      if (!parseInteger(o.value, INT64_MIN, INT64_MAX, &v)) {
        return fmt::format("start_timestamp must be an integer (microseconds), got \"{}\"",
                           o.value);
      }
    } else {
      return fmt::format("unknown file option \"{}\" (known: mode, speed, start_timestamp)", o.key);
    }
  }
  if (use == LcmUrlUse::kPublish && mode == "r") {
    return "a file:// URL opens the log for reading unless it says mode=w (or mode=a), and this "
           "program publishes";
  }
  return "";
}

}  // namespace

std::string lcmUrlProblem(std::string_view url, LcmUrlUse use) {
  if (url.empty()) return "";
  const std::size_t sep = url.find("://");
  if (sep == std::string_view::npos) {
    return "must look like PROVIDER://NETWORK?OPTION=VALUE, e.g. udpm://239.255.76.67:7667?ttl=1";
  }
  const std::string_view provider = url.substr(0, sep);
  const std::string_view rest = url.substr(sep + 3);
  const std::size_t question = rest.find('?');
  const std::string_view network = rest.substr(0, question);
  std::vector<Option> options;
  std::set<std::string_view> seen;
  if (question != std::string_view::npos) {
    std::string_view query = rest.substr(question + 1);
    while (!query.empty()) {
      const std::size_t end = query.find_first_of("&,");
      const std::string_view item = query.substr(0, end);
      const std::size_t equals = item.find('=');
      if (equals == 0 || equals == std::string_view::npos) {
        return fmt::format("option \"{}\" must be KEY=VALUE", item);
      }
      const Option o{item.substr(0, equals), item.substr(equals + 1)};
      if (!seen.insert(o.key).second) return fmt::format("option \"{}\" given twice", o.key);
      options.push_back(o);
      query = end == std::string_view::npos ? std::string_view{} : query.substr(end + 1);
    }
  }
  std::string why;
  if (provider == "udpm") {
    why = checkUdpm(network, options);
  } else if (provider == "memq") {
    if (!rest.empty()) why = "memq:// (in-process) takes no network and no options";
  } else if (provider == "tcpq") {
    why = checkTcpq(network, options);
  } else if (provider == "file") {
    why = checkFile(network, options, use);
  } else {
    why = fmt::format("unknown LCM provider \"{}\" (known: udpm, memq, tcpq, file)", provider);
  }
  return why.empty() ? why : fmt::format("\"{}\": {}", url, why);
}

}  // namespace edgetrack
