// SPDX-License-Identifier: Apache-2.0
#include "tracker/apriltag_table.h"

#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

std::optional<AprilTagOptions> parse(const std::string& text, std::string* error,
                                     AprilTagOptions start = {}) {
  return parseTomlText(text, "t.toml", error, [&](const toml::value& root) {
    AprilTagOptions o = start;
    TomlTableReader top(root, "", "t.toml");
    if (const toml::value* a = top.find("apriltag")) {
      TomlTableReader r(*a, "apriltag", "t.toml");
      readAprilTagTable(r, o);
    }
    return o;
  });
}

TEST(AprilTagTableTest, EveryKeyIsReadAndKeysNotGivenKeepTheirValues) {
  std::string error;
  AprilTagOptions start;
  start.minWhiteBlackDiff = 15;
  const auto o = parse(
      "[apriltag]\ndecimate = 3\nblur_sigma = -0.5\nthreads = 2\nrefine_edges = false\n"
      "sharpening = 0.5\nmin_decision_margin = 40\nmax_hamming = 2\nborder_margin_px = 4\n"
      "tracking = false\ndetect_budget_ms = 20\nmax_cpu_share = 0.5\n",
      &error, start);
  ASSERT_TRUE(o) << error;
  EXPECT_DOUBLE_EQ(o->decimate, 3);
  EXPECT_DOUBLE_EQ(o->blurSigma, -0.5);
  EXPECT_EQ(o->threads, 2);
  EXPECT_FALSE(o->refineEdges);
  EXPECT_DOUBLE_EQ(o->sharpening, 0.5);
  EXPECT_EQ(o->minWhiteBlackDiff, 15);  // not given: kept
  EXPECT_DOUBLE_EQ(o->minDecisionMargin, 40);
  EXPECT_EQ(o->maxHamming, 2);
  EXPECT_DOUBLE_EQ(o->borderMarginPx, 4);
  EXPECT_FALSE(o->trackingMode);
  EXPECT_DOUBLE_EQ(o->detectBudgetMs, 20);
  EXPECT_DOUBLE_EQ(o->maxCpuShare, 0.5);
}

TEST(AprilTagTableTest, WhatItWritesReadsBackTheSame) {
  AprilTagOptions o;
  o.decimate = 1.5;
  o.blurSigma = 0.8;
  o.minWhiteBlackDiff = 9;
  o.trackingMode = false;
  o.maxCpuShare = 0.125;
  std::string error;
  const auto back = parse(aprilTagTableText(o), &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(aprilTagTableText(*back), aprilTagTableText(o));
}

TEST(AprilTagTableTest, OutOfRangeAndUnknownKeysAreRefusedByName) {
  std::string error;
  for (const char* bad :
       {"decimate = 0.5", "decimate = 17", "blur_sigma = 11", "threads = 0", "max_hamming = 3",
        "min_white_black_diff = 256", "max_cpu_share = 1.5", "tracking_mode = true"}) {
    EXPECT_FALSE(parse(std::string("[apriltag]\n") + bad + "\n", &error)) << bad;
    const std::string key = std::string(bad).substr(0, std::string(bad).find(' '));
    EXPECT_NE(error.find(key), std::string::npos) << bad << ": " << error;
  }
}

}  // namespace
}  // namespace edgetrack
