// SPDX-License-Identifier: Apache-2.0
// lcmt_snapshot on the wire: the header checked by hand before LCM's decoder sizes anything.
#include "transport/snapshot_codec.h"

#include <cerrno>

namespace edgetrack {
namespace {

uint64_t readBigEndian(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

}  // namespace

int decodeSnapshot(const uint8_t* data, std::size_t size, lcmt_snapshot* out) {
  if (out == nullptr || data == nullptr) return -EINVAL;
  if (size < kSnapshotHeaderBytes) return -EMSGSIZE;
  if (static_cast<int64_t>(readBigEndian(data, 8)) != lcmt_snapshot::getHash()) return -EBADMSG;
  // Read the header ourselves: LCM's decoder would resize jpeg to whatever jpeg_size says.
  const auto utime = static_cast<int64_t>(readBigEndian(data + 8, 8));
  const auto sequence = static_cast<int64_t>(readBigEndian(data + 16, 8));
  const auto width = static_cast<int32_t>(readBigEndian(data + 28, 4));
  const auto height = static_cast<int32_t>(readBigEndian(data + 32, 4));
  const auto jpegSize = static_cast<int32_t>(readBigEndian(data + 36, 4));
  if (jpegSize < 1 || jpegSize > lcmt_snapshot::MAX_JPEG_BYTES) return -EDOM;
  if (size != kSnapshotHeaderBytes + static_cast<std::size_t>(jpegSize)) return -EMSGSIZE;
  if (utime < 0 || sequence < 0) return -EDOM;
  if (width < 1 || width > lcmt_snapshot::MAX_SIDE || height < 1 ||
      height > lcmt_snapshot::MAX_SIDE)
    return -EDOM;
  const uint8_t* jpeg = data + kSnapshotHeaderBytes;
  if (jpegSize < 2 || jpeg[0] != 0xFF || jpeg[1] != 0xD8) return -EDOM;
  const int rc = out->decode(data, 0, static_cast<int>(size));
  if (rc != static_cast<int>(size)) return -EMSGSIZE;
  return 0;
}

}  // namespace edgetrack
