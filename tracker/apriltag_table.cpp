// SPDX-License-Identifier: Apache-2.0
// The [apriltag] table of a configuration or a test-bed preset: one schema, read in one place.
#include "tracker/apriltag_table.h"

#include <fmt/format.h>

namespace edgetrack {

void readAprilTagTable(TomlTableReader& r, AprilTagOptions& o) {
  r.getDouble("decimate", o.decimate, 1.0, 16.0);
  r.getDouble("blur_sigma", o.blurSigma, -10.0, 10.0);
  r.getInt("threads", o.threads, 1, 64);
  r.getBool("refine_edges", o.refineEdges);
  r.getDouble("sharpening", o.sharpening, 0.0, 10.0);
  r.getInt("min_white_black_diff", o.minWhiteBlackDiff, 0, 255);
  r.getDouble("min_decision_margin", o.minDecisionMargin, 0.0, 1000.0);
  r.getInt("max_hamming", o.maxHamming, 0, 2);
  r.getDouble("border_margin_px", o.borderMarginPx, 0.0, 1000.0);
  r.getBool("tracking", o.trackingMode);
  r.getDouble("detect_budget_ms", o.detectBudgetMs, 0.0, 10000.0);
  r.getDouble("max_cpu_share", o.maxCpuShare, 0.0, 1.0);
  r.finish();
}

std::string aprilTagTableText(const AprilTagOptions& o) {
  return fmt::format(
      "[apriltag]\ndecimate = {}\nblur_sigma = {}\nthreads = {}\nrefine_edges = {}\n"
      "sharpening = {}\nmin_white_black_diff = {}\nmin_decision_margin = {}\nmax_hamming = {}\n"
      "border_margin_px = {}\ntracking = {}\ndetect_budget_ms = {}\nmax_cpu_share = {}\n\n",
      o.decimate, o.blurSigma, o.threads, o.refineEdges, o.sharpening, o.minWhiteBlackDiff,
      o.minDecisionMargin, o.maxHamming, o.borderMarginPx, o.trackingMode, o.detectBudgetMs,
      o.maxCpuShare);
}

}  // namespace edgetrack
