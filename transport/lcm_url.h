// SPDX-License-Identifier: Apache-2.0
// LCM URL validation: the grammar lcm_create parses, checked without opening a socket or a file.
#pragma once

#include <string>
#include <string_view>

namespace edgetrack {

/// What the URL is for: a publisher cannot use a file:// URL opened for reading.
enum class LcmUrlUse { kPublish, kSubscribe };

/// Why @p url would not give a working LCM instance, or "" when it would. The grammar is LCM's
/// (`provider://network?key=value&key=value`, options also separated by ','), for the providers
/// udpm (network `ADDRESS[:PORT]`, an IPv4 multicast address; options ttl 0..255 and
/// recv_buf_size), memq (nothing after `memq://`), tcpq (`HOST[:PORT]`, no options) and file (a
/// file name; options mode r/w/a, speed, start_timestamp). Where LCM only warns (an unknown
/// option, a ttl that is not a number) this refuses, so a typo does not fall back to a default
/// unseen. An empty URL means LCM's default ($LCM_DEFAULT_URL, else udpm) and passes.
std::string lcmUrlProblem(std::string_view url, LcmUrlUse use);

}  // namespace edgetrack
