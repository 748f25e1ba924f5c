// SPDX-License-Identifier: Apache-2.0
// Tests of the printable tag sheets: the printed cells are libapriltag's own image of each tag,
// at the size asked for, on pages that keep their margins.
#include "apps/common/tag_sheet.h"

#include <cmath>
#include <map>
#include <regex>

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <gtest/gtest.h>
#include <cstdlib>

#include "tracker/apriltag_family.h"

namespace edgetrack {
namespace {

struct Rect {
  double x, y, w, h;
};

// The rectangles of each <g id="tag-N"> group: the first is the paper outline, the rest black.
std::map<int, std::vector<Rect>> rectsByTag(const std::string& svg) {
  std::map<int, std::vector<Rect>> out;
  const std::regex group(R"re(<g id="tag-(\d+)">([\s\S]*?)</g>)re");
  const std::regex rect(
      R"re(<rect x="([-\d.e]+)" y="([-\d.e]+)" width="([-\d.e]+)" height="([-\d.e]+)")re");
  for (auto g = std::sregex_iterator(svg.begin(), svg.end(), group); g != std::sregex_iterator();
       ++g) {
    const std::string inner = (*g)[2];
    auto& rects = out[std::stoi((*g)[1])];
    for (auto r = std::sregex_iterator(inner.begin(), inner.end(), rect);
         r != std::sregex_iterator(); ++r) {
      rects.push_back(
          {std::stod((*r)[1]), std::stod((*r)[2]), std::stod((*r)[3]), std::stod((*r)[4])});
    }
  }
  return out;
}

// Checks one tag's printed cells against apriltag_to_image, libapriltag's own rendering.
void expectPrintedAsLibapriltagDraws(const std::vector<Rect>& rects, TagFamilyHandle& family,
                                     int id, double sizeMm) {
  ASSERT_GE(rects.size(), 2u);
  const Rect paper = rects[0];
  const int total = family.totalWidth();
  const double cell = sizeMm / family.widthAtBorder();
  const double ox = paper.x + (paper.w - total * cell) / 2;
  const double oy = paper.y + (paper.h - total * cell) / 2;
  std::vector<int> black(static_cast<std::size_t>(total * total), 0);
  for (std::size_t i = 1; i < rects.size(); ++i) {
    const Rect& r = rects[i];
    const double c0 = (r.x - ox) / cell, r0 = (r.y - oy) / cell;
    ASSERT_NEAR(c0, std::round(c0), 1e-6) << "rectangles sit on the cell grid";
    ASSERT_NEAR(r.h, cell, 1e-6);
    const int n = static_cast<int>(std::lround(r.w / cell));
    for (int k = 0; k < n; ++k) {
      const int col = static_cast<int>(std::lround(c0)) + k,
                row = static_cast<int>(std::lround(r0));
      ASSERT_TRUE(col >= 0 && col < total && row >= 0 && row < total);
      black[static_cast<std::size_t>(row * total + col)] = 1;
    }
  }
  image_u8_t* im = apriltag_to_image(family.get(), id);
  ASSERT_NE(im, nullptr);
  ASSERT_EQ(im->width, total);
  int wrong = 0;
  for (int row = 0; row < total; ++row) {
    for (int col = 0; col < total; ++col) {
      const bool libBlack = im->buf[row * im->stride + col] < 128;
      wrong += libBlack != (black[static_cast<std::size_t>(row * total + col)] == 1);
    }
  }
  // Debian's libapriltag 3.3 does not export image_u8_destroy; the image is two malloc'd blocks.
  free(im->buf);
  free(im);
  EXPECT_EQ(wrong, 0) << "tag " << id;
}

TEST(TagSheetTest, CubeSheetPrintsEveryFaceAsLibapriltagDrawsIt) {
  const TagLayout cube = cubeLayout("cube50", TagFamily::kTag36h11, 0.05, 0.04, 0);
  auto family = TagFamilyHandle::create(TagFamily::kTag36h11);
  ASSERT_NE(family, nullptr);
  std::string error;
  const auto pages = tagSheetSvg(
      cube.family, family->widthAtBorder(), family->totalWidth(),
      [&](int id, int cx, int cy) { return family->cellWhite(id, cx, cy); }, sheetTagsOf(cube),
      SheetOptions{}, &error);
  ASSERT_EQ(pages.size(), 1u) << error;
  EXPECT_NE(pages[0].find("width=\"210mm\" height=\"297mm\""), std::string::npos);
  const auto tags = rectsByTag(pages[0]);
  ASSERT_EQ(tags.size(), 6u);
  for (const auto& [id, rects] : tags) {
    EXPECT_NEAR(rects[0].w, 50.0, 1e-9);  // the face, as a cut line
    expectPrintedAsLibapriltagDraws(rects, *family, id, 40.0);
    EXPECT_GE(rects[0].x, 12.0);
    EXPECT_LE(rects[0].x + rects[0].w, 210.0 - 12.0);
  }
  // Each caption says which way up the tag goes on the cube.
  EXPECT_NE(pages[0].find("cube50 id 0 face +x top +z"), std::string::npos) << pages[0];
}

TEST(TagSheetTest, OtherFamiliesAndOverflowPages) {
  for (TagFamily f : {TagFamily::kTagStandard41h12, TagFamily::kTag25h9, TagFamily::kTag16h5}) {
    auto family = TagFamilyHandle::create(f);
    ASSERT_NE(family, nullptr);
    std::vector<SheetTag> tags;
    for (int id = 0; id < 20; ++id)
      tags.push_back({id, 0.06, 0.06 * tagFamilyPrintedRatio(f), "t"});
    std::string error;
    const auto pages = tagSheetSvg(
        f, family->widthAtBorder(), family->totalWidth(),
        [&](int id, int cx, int cy) { return family->cellWhite(id, cx, cy); }, tags, SheetOptions{},
        &error);
    ASSERT_GT(pages.size(), 1u) << "20 tags of 60 mm need more than one A4 page";
    int seen = 0;
    for (const std::string& page : pages) {
      for (const auto& [id, rects] : rectsByTag(page)) {
        ++seen;
        expectPrintedAsLibapriltagDraws(rects, *family, id, 60.0);
      }
    }
    EXPECT_EQ(seen, 20) << tagFamilyName(f);
  }
}

TEST(TagSheetTest, TagLargerThanThePageIsRefused) {
  std::string error;
  const auto pages = tagSheetSvg(
      TagFamily::kTag36h11, 8, 10, [](int, int, int) { return true; }, {{0, 0.3, 0.375, "big"}},
      SheetOptions{}, &error);
  EXPECT_TRUE(pages.empty());
  EXPECT_NE(error.find("does not fit"), std::string::npos) << error;
}

}  // namespace
}  // namespace edgetrack
