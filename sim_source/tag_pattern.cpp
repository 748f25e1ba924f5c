// SPDX-License-Identifier: Apache-2.0
// The printed cells of AprilTags, copied once from libapriltag's own family tables.
#include "sim_source/tag_pattern.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <bit>
#include <cerrno>

#include <fmt/format.h>

namespace edgetrack {
namespace {

struct FamilySource {
  TagFamily family;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

// libapriltag's destroy functions take the family back; a unique_ptr keeps that on every path.
struct FamilyDeleter {
  void (*destroy)(apriltag_family_t*);
  void operator()(apriltag_family_t* f) const { destroy(f); }
};

}  // namespace

int TagCells::blackCount() const { return std::popcount(black[0]) + std::popcount(black[1]); }

std::unique_ptr<TagCodebook> TagCodebook::create(std::string* error) {
  const FamilySource sources[] = {
      {TagFamily::kTag36h11, tag36h11_create, tag36h11_destroy},
      {TagFamily::kTagStandard41h12, tagStandard41h12_create, tagStandard41h12_destroy},
      {TagFamily::kTag25h9, tag25h9_create, tag25h9_destroy},
      {TagFamily::kTag16h5, tag16h5_create, tag16h5_destroy},
  };
  auto book = std::unique_ptr<TagCodebook>(new TagCodebook());
  for (const FamilySource& s : sources) {
    std::unique_ptr<apriltag_family_t, FamilyDeleter> raw(s.create(), FamilyDeleter{s.destroy});
    if (raw == nullptr) {
      if (error) *error = fmt::format("libapriltag could not create {}", tagFamilyName(s.family));
      return nullptr;
    }
    Family f;
    f.family = s.family;
    f.geometry.totalCells = raw->total_width;
    f.geometry.borderCells = raw->width_at_border;
    f.geometry.reversedBorder = raw->reversed_border;
    const int t = f.geometry.totalCells;
    const TagFamilyGeometry* expected = tagFamilyGeometry(s.family);
    if (expected == nullptr || expected->totalCells != t ||
        expected->borderCells != f.geometry.borderCells ||
        expected->reversedBorder != f.geometry.reversedBorder || t < 3 || t * t > 128 ||
        f.geometry.borderCells < 3 || f.geometry.borderCells > t ||
        (t - f.geometry.borderCells) % 2 != 0 || raw->nbits > 64 ||
        raw->ncodes != static_cast<uint32_t>(tagFamilyIdCount(s.family))) {
      if (error) {
        *error = fmt::format(
            "libapriltag's {} has a layout this renderer does not expect ({} ids of {} bits on "
            "{}x{} cells, border {})",
            tagFamilyName(s.family), raw->ncodes, raw->nbits, t, t, raw->width_at_border);
      }
      return nullptr;
    }
    f.codes.assign(raw->codes, raw->codes + raw->ncodes);
    const int borderStart = (t - f.geometry.borderCells) / 2;
    for (uint32_t i = 0; i < raw->nbits; ++i) {
      // uint32_t in the struct, but tagStandard41h12 stores negative offsets in it.
      const int x = static_cast<int32_t>(raw->bit_x[i]);
      const int y = static_cast<int32_t>(raw->bit_y[i]);
      if (x + borderStart < 0 || x + borderStart >= t || y + borderStart < 0 ||
          y + borderStart >= t) {
        if (error)
          *error = fmt::format("libapriltag's {}: bit {} lies outside its grid",
                               tagFamilyName(s.family), i);
        return nullptr;
      }
      f.bitX.push_back(x);
      f.bitY.push_back(y);
    }
    book->families_.push_back(std::move(f));
  }
  return book;
}

const TagCodebook::Family* TagCodebook::find(TagFamily family) const {
  for (const Family& f : families_) {
    if (f.family == family) return &f;
  }
  return nullptr;
}

const TagFamilyGeometry* tagFamilyGeometry(TagFamily family) {
  // total_width, width_at_border, reversed_border of libapriltag 3.3's families.
  static constexpr TagFamilyGeometry k36h11{10, 8, false};
  static constexpr TagFamilyGeometry k41h12{9, 5, true};
  static constexpr TagFamilyGeometry k25h9{9, 7, false};
  static constexpr TagFamilyGeometry k16h5{8, 6, false};
  switch (family) {
    case TagFamily::kTag36h11:
      return &k36h11;
    case TagFamily::kTagStandard41h12:
      return &k41h12;
    case TagFamily::kTag25h9:
      return &k25h9;
    case TagFamily::kTag16h5:
      return &k16h5;
  }
  return nullptr;
}

int TagCodebook::cells(TagFamily family, int tagId, TagCells* out) const {
  const Family* f = find(family);
  if (f == nullptr || tagId < 0 || static_cast<std::size_t>(tagId) >= f->codes.size()) {
    return -EINVAL;
  }
  const int t = f->geometry.totalCells;
  const int borderStart = (t - f->geometry.borderCells) / 2;
  // The ring libapriltag paints white: around the whole pattern for a normal border, the
  // border square itself for a reversed one (apriltag_to_image()).
  const int ring =
      f->geometry.reversedBorder ? f->geometry.borderCells : f->geometry.borderCells + 2;
  const int ringStart = (t - ring) / 2;
  const int ringEnd = ringStart + ring - 1;
  TagCells c;
  c.geometry = f->geometry;
  const auto setBlack = [&](int col, int row, bool black) {
    const int n = row * t + col;
    const uint64_t bit = uint64_t{1} << (n & 63);
    uint64_t& word = c.black[static_cast<std::size_t>(n >> 6)];
    word = black ? (word | bit) : (word & ~bit);
  };
  for (int row = 0; row < t; ++row) {
    for (int col = 0; col < t; ++col) {
      const bool onRing =
          (row == ringStart || row == ringEnd || col == ringStart || col == ringEnd) &&
          row >= ringStart && row <= ringEnd && col >= ringStart && col <= ringEnd;
      setBlack(col, row, !onRing);
    }
  }
  const uint64_t code = f->codes[static_cast<std::size_t>(tagId)];
  const int nbits = static_cast<int>(f->bitX.size());
  for (int i = 0; i < nbits; ++i) {
    if ((code >> (nbits - i - 1)) & 1u) {
      setBlack(f->bitX[static_cast<std::size_t>(i)] + borderStart,
               f->bitY[static_cast<std::size_t>(i)] + borderStart, false);
    }
  }
  *out = c;
  return 0;
}

}  // namespace edgetrack
