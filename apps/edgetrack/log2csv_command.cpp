// SPDX-License-Identifier: Apache-2.0
// edgetrack log2csv: turns an lcm-logger log into a CSV of the messages on one channel.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "edgetrack/lcmt_fused_target.hpp"
#include "edgetrack/lcmt_fusion_status.hpp"
#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_truth.hpp"
#include "transport/decode.h"
#include "transport/lcm_log_reader.h"

namespace edgetrack {
namespace {

struct Log2CsvOptions {
  std::string logPath;
  std::string outPath;  // empty: stdout
  std::string channel = "EDGETRACK_POSE";
};

// Full precision (%.17g) so a CSV value parses back to the very double that was published.
// The covariance (symmetric 6x6 over x, y, z [m] and rx, ry, rz [rad]) goes in as its 21
// upper-triangle entries, row by row: cov_I_J for I <= J, 0..5 in that order; all zero when
// covariance_valid is 0. They come last so that the columns before keep their places.
constexpr const char* kPoseHeader =
    "log_utime,channel,sequence,exposure_utime,available_utime,publish_utime,publish_wall_utime,"
    "camera_id,target_id,target_kind,x_m,y_m,z_m,qw,qx,qy,qz,reprojection_error_px,corner_count,"
    "flags,processing_us,covariance_valid,ambiguity,tag_ids,"
    "cov_0_0,cov_0_1,cov_0_2,cov_0_3,cov_0_4,cov_0_5,cov_1_1,cov_1_2,cov_1_3,cov_1_4,cov_1_5,"
    "cov_2_2,cov_2_3,cov_2_4,cov_2_5,cov_3_3,cov_3_4,cov_3_5,cov_4_4,cov_4_5,cov_5_5\n";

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
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) std::fprintf(out, ",%.17g", m.covariance[i * 6 + j]);
  }
  std::fputc('\n', out);
}

constexpr const char* kTruthHeader =
    "log_utime,channel,sequence,exposure_utime,camera_id,target_id,x_m,y_m,z_m,qw,qx,qy,qz\n";

void writeRow(std::FILE* out, int64_t logUtime, const std::string& channel, const lcmt_truth& m) {
  fmt::print(out, "{},{},{},{},{},{},", logUtime, channel, m.sequence, m.exposure_utime,
             m.camera_id, m.target_id);
  std::fprintf(out, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", m.position_m[0], m.position_m[1],
               m.position_m[2], m.orientation_wxyz[0], m.orientation_wxyz[1], m.orientation_wxyz[2],
               m.orientation_wxyz[3]);
}

// The 12x12 covariance stays out (it is 144 columns); the pose's standard deviations go in.
constexpr const char* kFusedHeader =
    "log_utime,channel,sequence,target_id,state,flags,utime,publish_utime,measurement_utime,"
    "measurement_camera_id,x_m,y_m,z_m,qw,qx,qy,qz,vx_mps,vy_mps,vz_mps,wx_radps,wy_radps,"
    "wz_radps,sigma_x_m,sigma_y_m,sigma_z_m,sigma_rx_rad,sigma_ry_rad,sigma_rz_rad,"
    "last_accepted_utime,accepted_count,camera_ids\n";

void writeRow(std::FILE* out, int64_t logUtime, const std::string& channel,
              const lcmt_fused_target& m) {
  fmt::print(out, "{},{},{},{},{},{},{},{},{},{},", logUtime, channel, m.sequence, m.target_id,
             static_cast<int>(m.state), m.flags, m.utime, m.publish_utime, m.measurement_utime,
             m.measurement_camera_id);
  const double* v[] = {m.position_m, m.orientation_wxyz, m.velocity_mps, m.angular_velocity_radps};
  const int n[] = {3, 4, 3, 3};
  for (int a = 0; a < 4; ++a) {
    for (int i = 0; i < n[a]; ++i) std::fprintf(out, "%.17g,", v[a][i]);
  }
  for (int i = 0; i < 6; ++i) std::fprintf(out, "%.17g,", std::sqrt(m.pose_covariance[i * 7]));
  fmt::print(out, "{},{},", m.last_accepted_utime, m.accepted_count);
  for (int k = 0; k < m.num_cameras && k < lcmt_fused_target::MAX_CAMERAS; ++k) {
    std::fprintf(out, k == 0 ? "%d" : ";%d", m.camera_ids[k]);
  }
  std::fputc('\n', out);
}

// One row per camera of each status (the targets' entries are in lcm-spy and the monitor).
constexpr const char* kFusionStatusHeader =
    "log_utime,channel,sequence,utime,wall_utime,interval_us,camera_id,alive,camera_state,"
    "since_last_message_us,pose_rate_hz,clock_valid,clock_offset_us,clock_uncertainty_us,"
    "clock_drift_ppm,clock_steps,realtime_steps,latency_count,latency_mean_us,latency_max_us,"
    "accepted,rejected,out_of_sequence,too_late,invalid,no_clock,num_targets,malformed_messages\n";

void writeRow(std::FILE* out, int64_t logUtime, const std::string& channel,
              const lcmt_fusion_status& m) {
  for (int i = 0; i < m.num_cameras && i < lcmt_fusion_status::MAX_CAMERAS; ++i) {
    fmt::print(out, "{},{},{},{},{},{},{},{},{},{},", logUtime, channel, m.sequence, m.utime,
               m.wall_utime, m.interval_us, m.camera_id[i], static_cast<int>(m.alive[i]),
               static_cast<int>(m.camera_state[i]), m.since_last_message_us[i]);
    std::fprintf(out, "%.17g,%d,%.17g,%.17g,%.17g,", m.pose_rate_hz[i], m.clock_valid[i],
                 m.clock_offset_us[i], m.clock_uncertainty_us[i], m.clock_drift_ppm[i]);
    fmt::print(out, "{},{},{},", m.clock_steps[i], m.realtime_steps[i], m.latency_count[i]);
    std::fprintf(out, "%.17g,", m.latency_mean_us[i]);
    fmt::print(out, "{},{},{},{},{},{},{},{},{}\n", m.latency_max_us[i], m.measurements_accepted[i],
               m.measurements_rejected[i], m.measurements_out_of_sequence[i],
               m.measurements_too_late[i], m.measurements_invalid[i], m.measurements_no_clock[i],
               m.num_targets, m.malformed_messages);
  }
}

// The message types log2csv writes, told apart by their fingerprint (the first 8 bytes).
enum class LogType { kUnknown, kPose, kTruth, kFusedTarget, kFusionStatus };

LogType typeOf(const uint8_t* data, std::size_t size) {
  if (size < 8) return LogType::kUnknown;
  uint64_t hash = 0;
  for (int i = 0; i < 8; ++i) hash = (hash << 8) | data[i];
  const auto h = static_cast<int64_t>(hash);
  if (h == lcmt_pose::getHash()) return LogType::kPose;
  if (h == lcmt_truth::getHash()) return LogType::kTruth;
  if (h == lcmt_fused_target::getHash()) return LogType::kFusedTarget;
  if (h == lcmt_fusion_status::getHash()) return LogType::kFusionStatus;
  return LogType::kUnknown;
}

const char* typeName(LogType t) {
  switch (t) {
    case LogType::kPose:
      return "lcmt_pose";
    case LogType::kTruth:
      return "lcmt_truth";
    case LogType::kFusedTarget:
      return "lcmt_fused_target";
    case LogType::kFusionStatus:
      return "lcmt_fusion_status";
    case LogType::kUnknown:
      break;
  }
  return "an edgetrack type";
}

const char* headerOf(LogType t) {
  switch (t) {
    case LogType::kTruth:
      return kTruthHeader;
    case LogType::kFusedTarget:
      return kFusedHeader;
    case LogType::kFusionStatus:
      return kFusionStatusHeader;
    default:
      return kPoseHeader;
  }
}

template <typename Message>
int decodeAndWrite(std::FILE* out, const LcmLogEvent& e) {
  Message m{};
  const int rc = decode(e.data, e.size, &m);
  if (rc == 0) writeRow(out, e.timestampUtime, e.channel, m);
  return rc;
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

int run(const Log2CsvOptions& o) {
  // Our own reader, not liblcm's: that one allocates whatever length a header claims and stops
  // at the first bad header as if the log ended there.
  std::string openError;
  const auto log = LcmLogReader::open(o.logPath, &openError);
  if (!log) {
    std::fprintf(stderr, "edgetrack log2csv: %s: %s\n", o.logPath.c_str(), openError.c_str());
    return kExitDataError;
  }
  const uint64_t size = log->fileSize();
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
  // The channel's type is its first message's; a header for lcmt_pose if it has none.
  uint64_t events = 0, rows = 0, malformed = 0;
  LogType type = LogType::kUnknown;
  LcmLogEvent event;
  int readRc = 0;
  while ((readRc = log->next(&event)) > 0) {
    const LcmLogEvent* e = &event;
    ++events;
    if (e->channel != o.channel) continue;
    const auto* data = e->data;
    const auto length = e->size;
    if (type == LogType::kUnknown) {
      type = typeOf(data, length);
      if (type != LogType::kUnknown) std::fputs(headerOf(type), out);
    }
    int rc = -EBADMSG;
    switch (type) {
      case LogType::kPose:
        rc = decodeAndWrite<lcmt_pose>(out, *e);
        break;
      case LogType::kTruth:
        rc = decodeAndWrite<lcmt_truth>(out, *e);
        break;
      case LogType::kFusedTarget:
        rc = decodeAndWrite<lcmt_fused_target>(out, *e);
        break;
      case LogType::kFusionStatus:
        rc = decodeAndWrite<lcmt_fusion_status>(out, *e);
        break;
      case LogType::kUnknown:
        break;
    }
    if (rc < 0) {
      // Rate-limited: the first few are named, the rest counted.
      if (++malformed <= 5) {
        std::fprintf(stderr, "edgetrack log2csv: %s: event %lld on %s is not a valid %s: %s\n",
                     o.logPath.c_str(), static_cast<long long>(e->eventNumber), e->channel.c_str(),
                     typeName(type), std::strerror(-rc));
      }
      continue;
    }
    ++rows;
  }
  if (type == LogType::kUnknown) std::fputs(kPoseHeader, out);
  if (std::ferror(out) != 0) {
    std::fprintf(stderr, "edgetrack log2csv: write error\n");
    return kExitRuntime;
  }
  if (readRc < 0) {
    std::fprintf(stderr, "edgetrack log2csv: %s: read error: %s\n", o.logPath.c_str(),
                 std::strerror(-readRc));
    return kExitDataError;
  }
  const LcmLogStats& st = log->stats();
  if (st.badHeaders > 0) {
    std::fprintf(stderr,
                 "edgetrack log2csv: %s: %llu bad event headers, %llu bytes skipped to the next "
                 "sync word\n",
                 o.logPath.c_str(), static_cast<unsigned long long>(st.badHeaders),
                 static_cast<unsigned long long>(st.bytesSkipped));
  }
  if (st.truncated) {
    std::fprintf(stderr,
                 "edgetrack log2csv: %s: truncated: the last event is cut short (%llu "
                 "bytes of it in the file)\n",
                 o.logPath.c_str(), static_cast<unsigned long long>(st.truncatedBytes));
  }
  if (events == 0 && size > 0) {
    std::fprintf(stderr, "edgetrack log2csv: %s: not an LCM log (no event could be read)\n",
                 o.logPath.c_str());
    return kExitDataError;
  }
  std::fprintf(stderr, "edgetrack log2csv: %llu events, %llu %s messages on %s, %llu malformed\n",
               static_cast<unsigned long long>(events), static_cast<unsigned long long>(rows),
               type == LogType::kUnknown ? "lcmt_pose" : typeName(type), o.channel.c_str(),
               static_cast<unsigned long long>(malformed));
  return malformed > 0 || st.badHeaders > 0 || st.truncated ? kExitDataError : kExitOk;
}

}  // namespace

CommandRunner addLog2CsvCommand(CLI::App& app) {
  auto opts = std::make_shared<Log2CsvOptions>();
  CLI::App* sub = app.add_subcommand(
      "log2csv",
      "write one channel of an lcm-logger log as CSV, full precision: a row per lcmt_pose, "
      "lcmt_truth or lcmt_fused_target, a row per camera of each lcmt_fusion_status. Exit 0 when "
      "every event was read and decoded; 65 when anything was not (malformed messages, bad event "
      "headers skipped, a truncated last event; counts on stderr), the rows that could be read "
      "written all the same");
  sub->add_option("log", opts->logPath, "the log file lcm-logger wrote")->required();
  sub->add_option("-o,--output", opts->outPath, "CSV file to write (default: stdout)");
  sub->add_option("--channel", opts->channel,
                  "the channel (its type is recognised by the messages' fingerprint)")
      ->capture_default_str();
  return [opts] { return run(*opts); };
}

}  // namespace edgetrack
