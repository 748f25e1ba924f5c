// SPDX-License-Identifier: Apache-2.0
// openMessageSource: our own receiver for udpm://, liblcm for every other provider.
#include "transport/message_source.h"

#include <cstdlib>

#include "transport/lcm_bus.h"
#include "transport/udpm_receiver.h"

namespace edgetrack {

std::string resolveLcmUrl(const std::string& url) {
  if (!url.empty()) return url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  return env != nullptr && *env != '\0' ? std::string(env)
                                        : std::string("udpm://239.255.76.67:7667");
}

bool isUdpmUrl(const std::string& url) { return url.rfind("udpm://", 0) == 0; }

std::unique_ptr<MessageSource> openMessageSource(const std::string& url, std::string* error) {
  const std::string resolved = resolveLcmUrl(url);
  // liblcm 1.3.1's udpm receive thread trusts the fragment header's offset and size (a sum that
  // wraps past 2^32 writes outside its buffer): datagrams from the network go to our own parser.
  if (isUdpmUrl(resolved)) return UdpmReceiver::create(resolved, error);
  return LcmBus::create(resolved, error);
}

}  // namespace edgetrack
