// SPDX-License-Identifier: Apache-2.0
// Tests of the tag codebook: every tag's cells against libapriltag's own drawing of it.
#include "sim_source/tag_pattern.h"

#include <apriltag/apriltag.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdlib>
#include <memory>

#include "tests/sim_source/tag_detect.h"

namespace edgetrack {
namespace {

struct FamilyCase {
  TagFamily family;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

// Debian's libapriltag exports apriltag_to_image() but not image_u8_destroy(); the image is two
// calloc()s (image_u8_create_stride in its common/image_u8.c), freed the same way here.
void freeImage(image_u8_t* im) {
  if (im == nullptr) return;
  std::free(im->buf);
  std::free(im);
}

class TagCodebookTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    dut_ = TagCodebook::create(&error);
    ASSERT_NE(dut_, nullptr) << error;
  }
  std::unique_ptr<TagCodebook> dut_;
};

TEST_F(TagCodebookTest, EveryTagOfEveryFamilyMatchesApriltagToImage) {
  const FamilyCase cases[] = {
      {TagFamily::kTag36h11, tag36h11_create, tag36h11_destroy},
      {TagFamily::kTagStandard41h12, tagStandard41h12_create, tagStandard41h12_destroy},
      {TagFamily::kTag25h9, tag25h9_create, tag25h9_destroy},
      {TagFamily::kTag16h5, tag16h5_create, tag16h5_destroy},
  };
  for (const FamilyCase& c : cases) {
    std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> fam(c.create(), c.destroy);
    ASSERT_EQ(static_cast<int>(fam->ncodes), tagFamilyIdCount(c.family));
    const TagFamilyGeometry* g = tagFamilyGeometry(c.family);
    ASSERT_NE(g, nullptr);
    EXPECT_EQ(g->totalCells, fam->total_width);
    EXPECT_EQ(g->borderCells, fam->width_at_border);
    int mismatches = 0;
    for (int id = 0; id < static_cast<int>(fam->ncodes); ++id) {
      TagCells cells;
      ASSERT_EQ(dut_->cells(c.family, id, &cells), 0);
      std::unique_ptr<image_u8_t, void (*)(image_u8_t*)> im(apriltag_to_image(fam.get(), id),
                                                            freeImage);
      ASSERT_EQ(im->width, g->totalCells);
      for (int row = 0; row < im->height; ++row) {
        for (int col = 0; col < im->width; ++col) {
          const bool black = im->buf[row * im->stride + col] == 0;
          if (black != cells.isBlack(col, row)) ++mismatches;
        }
      }
    }
    EXPECT_EQ(mismatches, 0) << tagFamilyName(c.family);
  }
}

TEST_F(TagCodebookTest, ABorderSquareIsBlackAndItsRingWhite) {
  TagCells cells;
  ASSERT_EQ(dut_->cells(TagFamily::kTag36h11, 0, &cells), 0);
  for (int i = 0; i < 10; ++i) {
    EXPECT_FALSE(cells.isBlack(i, 0));  // the white ring around the border
    EXPECT_FALSE(cells.isBlack(0, i));
    if (i >= 1 && i <= 8) {
      EXPECT_TRUE(cells.isBlack(i, 1));  // the black border square
      EXPECT_TRUE(cells.isBlack(8, i));
    }
  }
  EXPECT_FALSE(cells.isBlack(-1, 3));
  EXPECT_FALSE(cells.isBlack(3, 10));
}

TEST_F(TagCodebookTest, RefusesIdsOutsideTheFamily) {
  TagCells cells;
  EXPECT_EQ(dut_->cells(TagFamily::kTag36h11, -1, &cells), -EINVAL);
  EXPECT_EQ(dut_->cells(TagFamily::kTag36h11, 587, &cells), -EINVAL);
  EXPECT_EQ(dut_->cells(TagFamily::kTag16h5, 30, &cells), -EINVAL);
  EXPECT_EQ(dut_->cells(static_cast<TagFamily>(99), 0, &cells), -EINVAL);
  EXPECT_EQ(dut_->cells(TagFamily::kTag16h5, 29, &cells), 0);
  EXPECT_EQ(tagFamilyGeometry(static_cast<TagFamily>(99)), nullptr);
}

TEST(TagFamilyGeometryTest, InkOfAReversedBorderReachesThePatternsEdge) {
  EXPECT_EQ(tagFamilyGeometry(TagFamily::kTag36h11)->inkCells(), 8);
  EXPECT_EQ(tagFamilyGeometry(TagFamily::kTagStandard41h12)->inkCells(), 9);
}

}  // namespace
}  // namespace edgetrack
