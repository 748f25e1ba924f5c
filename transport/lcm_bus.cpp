// SPDX-License-Identifier: Apache-2.0
// LcmBus: the C++ LCM object owns the instance; publishing and subscribing go through the C API.
#include "transport/lcm_bus.h"

#include <lcm/lcm.h>
#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <climits>
#include <cstring>
#include <new>
#include <utility>

namespace edgetrack {

struct LcmBus::Subscription {
  RawHandler handler;
  lcm_subscription_t* handle = nullptr;

  static void onMessage(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
    auto* self = static_cast<Subscription*>(user);
    if (self->handler) {
      self->handler(channel, static_cast<const uint8_t*>(rbuf->data), rbuf->data_size,
                    rbuf->recv_utime);
    }
  }
};

std::unique_ptr<LcmBus> LcmBus::create(const std::string& url, std::string* error) {
  // lcm::LCM's constructor does not throw; a failed lcm_create() only shows as good() == false.
  auto instance = std::unique_ptr<lcm::LCM>(new (std::nothrow) lcm::LCM(url));
  if (!instance) {
    if (error) *error = "out of memory creating LCM";
    return nullptr;
  }
  if (!instance->good()) {
    if (error) {
      *error = "LCM failed to initialise for URL '" + (url.empty() ? "<default>" : url) +
               "': check the URL's form (provider://address?options); for udpm:// the multicast "
               "group must be routable (e.g. 'ip route add 224.0.0.0/4 dev lo' in a private "
               "network namespace)";
    }
    return nullptr;
  }
  return std::unique_ptr<LcmBus>(new (std::nothrow) LcmBus(std::move(instance), url));
}

LcmBus::LcmBus(std::unique_ptr<lcm::LCM> lcm, std::string url)
    : lcm_(std::move(lcm)), url_(std::move(url)) {}

LcmBus::~LcmBus() {
  // Unsubscribe before the handlers' storage goes, so LCM can never call into freed memory.
  for (auto& sub : subscriptions_) lcm_unsubscribe(lcm_->getUnderlyingLCM(), sub->handle);
  subscriptions_.clear();
}

int LcmBus::publish(const char* channel, const uint8_t* data, std::size_t size) {
  if (channel == nullptr || channel[0] == '\0') return -EINVAL;
  if (std::strlen(channel) > LCM_MAX_CHANNEL_NAME_LENGTH) return -EINVAL;
  if (size > static_cast<std::size_t>(UINT_MAX)) return -EMSGSIZE;
  if (data == nullptr && size != 0) return -EINVAL;
  // lcm::LCM::publish takes const std::string&, which would build a std::string from our
  // const char* on every call: the C call does not allocate.
  errno = 0;
  int rc = lcm_publish(lcm_->getUnderlyingLCM(), channel, data, static_cast<unsigned int>(size));
  if (rc < 0) return errno != 0 ? -errno : -EIO;
  return 0;
}

int LcmBus::handleTimeout(int timeoutMs) {
  errno = 0;
  int rc = lcm_->handleTimeout(timeoutMs);
  if (rc < 0) return errno != 0 ? -errno : -EIO;
  return rc > 0 ? 1 : 0;
}

int LcmBus::fd() {
  int rc = lcm_->getFileno();
  return rc >= 0 ? rc : -EBADF;
}

int LcmBus::subscribeRaw(const std::string& channel, RawHandler handler) {
  if (channel.empty() || !handler) return -EINVAL;
  auto sub = std::unique_ptr<Subscription>(new (std::nothrow) Subscription{std::move(handler)});
  if (!sub) return -ENOMEM;
  sub->handle =
      lcm_subscribe(lcm_->getUnderlyingLCM(), channel.c_str(), &Subscription::onMessage, sub.get());
  if (sub->handle == nullptr) return -EINVAL;
  subscriptions_.push_back(std::move(sub));
  return 0;
}

}  // namespace edgetrack
