// SPDX-License-Identifier: Apache-2.0
// Reads a small text input file (configuration, layout, calibration) with its size bounded.
#include "common/text_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "common/unique_fd.h"

namespace edgetrack {
namespace {

const char* kindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "is a directory";
  if (S_ISFIFO(mode)) return "is a FIFO";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "is a device";
  if (S_ISSOCK(mode)) return "is a socket";
  return "is not a regular file";
}

void setError(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
}

}  // namespace

bool readBoundedTextFile(const std::string& path, std::size_t maxBytes, std::string* text,
                         std::string* error) {
  // O_NONBLOCK: opening a FIFO with no writer would otherwise hang here before fstat can refuse
  // it. It changes nothing for a regular file.
  const UniqueFd owner(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  const int fd = owner.get();
  if (fd < 0) {
    setError(error, fmt::format("{}: cannot open: {}", path,
                                errno == ENOENT ? "no such file" : std::strerror(errno)));
    return false;
  }
  struct stat st {};
  bool ok = false;
  if (::fstat(fd, &st) != 0) {
    setError(error, fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  } else if (!S_ISREG(st.st_mode)) {
    setError(error, fmt::format("{}: cannot read: {} (a regular file is needed)", path,
                                kindOf(st.st_mode)));
  } else if (static_cast<std::size_t>(st.st_size) > maxBytes) {
    setError(error, fmt::format("{}: cannot read: {} bytes, more than the {} bytes allowed", path,
                                st.st_size, maxBytes));
  } else {
    // One byte more than fstat said is asked for, so a file that grows meanwhile is noticed.
    std::string all(static_cast<std::size_t>(st.st_size) + 1, '\0');
    std::size_t got = 0;
    ok = true;
    while (got < all.size()) {
      const ssize_t n = ::read(fd, all.data() + got, all.size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        setError(error, fmt::format("{}: cannot read: {}", path, std::strerror(errno)));
        ok = false;
        break;
      }
      if (n == 0) break;
      got += static_cast<std::size_t>(n);
    }
    if (ok && got == all.size()) {
      setError(error, fmt::format("{}: cannot read: it grew while being read", path));
      ok = false;
    }
    if (ok) {
      all.resize(got);
      *text = std::move(all);
    }
  }
  return ok;
}

}  // namespace edgetrack
