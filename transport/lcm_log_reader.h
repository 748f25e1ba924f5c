// SPDX-License-Identifier: Apache-2.0
// Reads lcm-logger's log files with every length checked against the file, resynchronising past
// damage instead of trusting (or stopping at) a bad event header.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace edgetrack {

/// One event of a log; channel and data are owned by the reader and valid until the next call.
struct LcmLogEvent {
  int64_t eventNumber = 0;
  int64_t timestampUtime = 0;  ///< microseconds since the Unix epoch, as lcm-logger stamped it
  std::string channel;
  const uint8_t* data = nullptr;
  std::size_t size = 0;
  uint64_t fileOffset = 0;  ///< where the event's sync word is
};

/// What the reader had to step over, totals so far.
struct LcmLogStats {
  uint64_t events = 0;        ///< events returned
  uint64_t badHeaders = 0;    ///< places where no valid event header was (bad sync word or lengths)
  uint64_t bytesSkipped = 0;  ///< bytes stepped over to the next sync word
  bool truncated = false;     ///< the file ends inside an event (header or body)
  uint64_t truncatedBytes = 0;  ///< bytes of that last, incomplete event
};

/// LCM's log format (eventlog.c), integers big-endian, one event after another:
///   uint32 sync word 0xEDA1DA01, int64 event number, int64 timestamp, int32 channel length,
///   int32 data length, channel (not NUL-terminated), data.
/// A header is valid when its channel length is 1..kMaxChannelLength and its data length is
/// 0..maxEventSize and the event ends within the file. After an invalid one the reader looks for
/// the next sync word and goes on from there; if there is none, an event whose lengths are
/// plausible but which runs past the end is a truncation, anything else skipped bytes.
class LcmLogReader {
 public:
  static constexpr uint32_t kSyncWord = 0xEDA1DA01;
  static constexpr std::size_t kHeaderSize = 28;
  static constexpr int32_t kMaxChannelLength = 255;
  /// Default bound on one event's data.
  static constexpr std::size_t kDefaultMaxEventSize = 64u << 20;

  /// Opens @p path for reading. @return the reader, or nullptr with a reason in @p error.
  static std::unique_ptr<LcmLogReader> open(const std::string& path, std::string* error,
                                            std::size_t maxEventSize = kDefaultMaxEventSize);
  ~LcmLogReader();
  LcmLogReader(const LcmLogReader&) = delete;
  LcmLogReader& operator=(const LcmLogReader&) = delete;

  /// Reads the next valid event into @p out. @return 1 for an event, 0 at the end of the file,
  /// -errno on a read error.
  int next(LcmLogEvent* out);

  const LcmLogStats& stats() const { return stats_; }
  uint64_t fileSize() const { return fileSize_; }

 private:
  LcmLogReader(std::FILE* file, uint64_t size, std::size_t maxEventSize);
  int readAt(uint64_t offset, void* into, std::size_t size);
  // The offset of the first sync word at or after @p from, or fileSize_ if none.
  int findSync(uint64_t from, uint64_t* found);

  std::FILE* file_;
  uint64_t fileSize_;
  std::size_t maxEventSize_;
  uint64_t position_ = 0;
  std::vector<uint8_t> data_;
  LcmLogStats stats_;
};

}  // namespace edgetrack
