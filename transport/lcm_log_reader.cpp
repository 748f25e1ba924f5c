// SPDX-License-Identifier: Apache-2.0
// LcmLogReader (see lcm_log_reader.h).
#include "transport/lcm_log_reader.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <new>

namespace edgetrack {
namespace {

uint64_t be(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

}  // namespace

std::unique_ptr<LcmLogReader> LcmLogReader::open(const std::string& path, std::string* error,
                                                 std::size_t maxEventSize) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    if (error) *error = std::string("cannot open: ") + std::strerror(errno);
    return nullptr;
  }
  struct stat st {};
  if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
    if (error) *error = "not a regular file";
    std::fclose(f);
    return nullptr;
  }
  auto reader = std::unique_ptr<LcmLogReader>(
      new (std::nothrow) LcmLogReader(f, static_cast<uint64_t>(st.st_size), maxEventSize));
  if (!reader) {
    std::fclose(f);
    if (error) *error = "out of memory";
  }
  return reader;
}

LcmLogReader::LcmLogReader(std::FILE* file, uint64_t size, std::size_t maxEventSize)
    : file_(file), fileSize_(size), maxEventSize_(maxEventSize) {}

LcmLogReader::~LcmLogReader() { std::fclose(file_); }

int LcmLogReader::readAt(uint64_t offset, void* into, std::size_t size) {
  if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0) return -errno;
  if (std::fread(into, 1, size, file_) != size) return std::ferror(file_) ? -EIO : -ENODATA;
  return 0;
}

int LcmLogReader::findSync(uint64_t from, uint64_t* found) {
  *found = fileSize_;
  if (from >= fileSize_ || fseeko(file_, static_cast<off_t>(from), SEEK_SET) != 0) return 0;
  uint32_t window = 0;
  uint64_t offset = from;
  for (int c = std::fgetc(file_); c != EOF; c = std::fgetc(file_), ++offset) {
    window = (window << 8) | static_cast<uint32_t>(c);
    if (offset - from >= 3 && window == kSyncWord) {
      *found = offset - 3;
      return 0;
    }
  }
  return std::ferror(file_) ? -EIO : 0;
}

int LcmLogReader::next(LcmLogEvent* out) {
  while (position_ < fileSize_) {
    const uint64_t at = position_;
    const uint64_t left = fileSize_ - at;
    uint8_t header[kHeaderSize];
    const std::size_t got = left < kHeaderSize ? static_cast<std::size_t>(left) : kHeaderSize;
    if (const int rc = readAt(at, header, got); rc < 0) return rc;
    const bool sync = got >= 4 && be(header, 4) == kSyncWord;
    // plausible: the header's own fields are in range; fits: and the event ends in the file.
    bool plausible = false;
    bool fits = false;
    int32_t channelLength = 0;
    int32_t dataLength = 0;
    if (sync && got == kHeaderSize) {
      channelLength = static_cast<int32_t>(be(header + 20, 4));
      dataLength = static_cast<int32_t>(be(header + 24, 4));
      plausible = channelLength >= 1 && channelLength <= kMaxChannelLength && dataLength >= 0 &&
                  static_cast<uint64_t>(dataLength) <= maxEventSize_;
      fits = plausible && kHeaderSize + uint64_t(channelLength) + uint64_t(dataLength) <= left;
    } else if (sync) {
      plausible = true;  // a header cut short by the end of the file
    }
    if (!fits) {
      uint64_t nextSync = fileSize_;
      if (const int rc = findSync(at + 1, &nextSync); rc < 0) return rc;
      if (nextSync == fileSize_ && plausible) {
        stats_.truncated = true;
        stats_.truncatedBytes = left;
      } else {
        ++stats_.badHeaders;
        stats_.bytesSkipped += nextSync - at;
      }
      position_ = nextSync;
      continue;
    }
    const std::size_t bodySize = static_cast<std::size_t>(channelLength) + dataLength;
    data_.resize(bodySize);
    if (const int rc = readAt(at + kHeaderSize, data_.data(), bodySize); rc < 0) return rc;
    out->eventNumber = static_cast<int64_t>(be(header + 4, 8));
    out->timestampUtime = static_cast<int64_t>(be(header + 12, 8));
    out->channel.assign(reinterpret_cast<const char*>(data_.data()),
                        static_cast<std::size_t>(channelLength));
    out->data = data_.data() + channelLength;
    out->size = static_cast<std::size_t>(dataLength);
    out->fileOffset = at;
    position_ = at + kHeaderSize + bodySize;
    ++stats_.events;
    return 1;
  }
  return 0;
}

}  // namespace edgetrack
