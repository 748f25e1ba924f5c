// SPDX-License-Identifier: Apache-2.0
// edgetrack log2csv: turns an lcm-logger log into a CSV of the poses on one channel.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <lcm/lcm-cpp.hpp>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "edgetrack/lcmt_pose.hpp"
#include "transport/decode.h"

namespace edgetrack {
namespace {

struct Log2CsvOptions {
  std::string logPath;
  std::string outPath;  // empty: stdout
  std::string channel = "EDGETRACK_POSE";
};

// Full precision (%.17g) so a CSV value parses back to the very double that was published.
constexpr const char* kHeader =
    "log_utime,channel,sequence,exposure_utime,available_utime,publish_utime,publish_wall_utime,"
    "camera_id,target_id,target_kind,x_m,y_m,z_m,qw,qx,qy,qz,reprojection_error_px,corner_count,"
    "flags,processing_us,covariance_valid,ambiguity,tag_ids\n";

void writeRow(std::FILE* out, int64_t logUtime, const std::string& channel, const lcmt_pose& m) {
  fmt::print(out, "{},{},{},{},{},{},{},{},{},{},", logUtime, channel, m.sequence, m.exposure_utime,
             m.available_utime, m.publish_utime, m.publish_wall_utime, m.camera_id, m.target_id,
             static_cast<int>(m.target_kind));
  std::fprintf(out, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,", m.position_m[0],
               m.position_m[1], m.position_m[2], m.orientation_wxyz[0], m.orientation_wxyz[1],
               m.orientation_wxyz[2], m.orientation_wxyz[3], m.reprojection_error_px);
  std::fprintf(out, "%d,%d,%.17g,%d,%.17g,", m.corner_count, m.flags, m.processing_us,
               m.covariance_valid ? 1 : 0, m.ambiguity);
  // The ids in one column, ';'-separated, so the column count never depends on the message.
  for (int k = 0; k < m.tag_count && k < lcmt_pose::MAX_TAGS; ++k) {
    std::fprintf(out, k == 0 ? "%d" : ";%d", m.tag_ids[k]);
  }
  std::fputc('\n', out);
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

int run(const Log2CsvOptions& o) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(o.logPath, ec);
  if (ec) {
    std::fprintf(stderr, "edgetrack log2csv: %s: %s\n", o.logPath.c_str(), ec.message().c_str());
    return kExitDataError;
  }
  lcm::LogFile log(o.logPath, "r");
  if (!log.good()) {
    std::fprintf(stderr, "edgetrack log2csv: %s: cannot open: %s\n", o.logPath.c_str(),
                 std::strerror(errno));
    return kExitDataError;
  }
  std::unique_ptr<std::FILE, FileCloser> owned;
  std::FILE* out = stdout;
  if (!o.outPath.empty()) {
    owned.reset(std::fopen(o.outPath.c_str(), "w"));
    if (!owned) {
      std::fprintf(stderr, "edgetrack log2csv: %s: cannot write: %s\n", o.outPath.c_str(),
                   std::strerror(errno));
      return kExitRuntime;
    }
    out = owned.get();
  }
  std::fputs(kHeader, out);
  uint64_t events = 0, poses = 0, malformed = 0;
  lcmt_pose m{};
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    ++events;
    if (e->channel != o.channel) continue;
    const int rc =
        decode(static_cast<const uint8_t*>(e->data), static_cast<size_t>(e->datalen), &m);
    if (rc < 0) {
      // Rate-limited: the first few are named, the rest counted.
      if (++malformed <= 5) {
        std::fprintf(stderr,
                     "edgetrack log2csv: %s: event %lld on %s is not a valid lcmt_pose: %s\n",
                     o.logPath.c_str(), static_cast<long long>(e->eventnum), e->channel.c_str(),
                     std::strerror(-rc));
      }
      continue;
    }
    ++poses;
    writeRow(out, e->timestamp, e->channel, m);
  }
  if (std::ferror(out) != 0) {
    std::fprintf(stderr, "edgetrack log2csv: write error\n");
    return kExitRuntime;
  }
  if (events == 0 && size > 0) {
    std::fprintf(stderr, "edgetrack log2csv: %s: not an LCM log (no event could be read)\n",
                 o.logPath.c_str());
    return kExitDataError;
  }
  std::fprintf(stderr, "edgetrack log2csv: %llu events, %llu poses on %s, %llu malformed\n",
               static_cast<unsigned long long>(events), static_cast<unsigned long long>(poses),
               o.channel.c_str(), static_cast<unsigned long long>(malformed));
  return malformed > 0 ? kExitDataError : kExitOk;
}

}  // namespace

CommandRunner addLog2CsvCommand(CLI::App& app) {
  auto opts = std::make_shared<Log2CsvOptions>();
  CLI::App* sub = app.add_subcommand(
      "log2csv",
      "write the poses in an lcm-logger log as CSV (one row per lcmt_pose, full precision)");
  sub->add_option("log", opts->logPath, "the log file lcm-logger wrote")->required();
  sub->add_option("-o,--output", opts->outPath, "CSV file to write (default: stdout)");
  sub->add_option("--channel", opts->channel, "the pose channel")->capture_default_str();
  return [opts] { return run(*opts); };
}

}  // namespace edgetrack
