// SPDX-License-Identifier: Apache-2.0
// A move-only owner of one file descriptor, closed when the owner goes away.
#pragma once

#include <unistd.h>

namespace edgetrack {

/// Owns a file descriptor the way std::unique_ptr owns memory: exactly one owner, closed in the
/// destructor or by reset(). -1 means "none".
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) reset(other.release());
    return *this;
  }
  ~UniqueFd() { reset(); }

  int get() const { return fd_; }
  bool isValid() const { return fd_ >= 0; }
  /// Gives up ownership without closing; the caller now owns the descriptor.
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  /// Closes the current descriptor (if any) and takes ownership of `fd`.
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

}  // namespace edgetrack
