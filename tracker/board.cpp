// SPDX-License-Identifier: Apache-2.0
// The checkerboard's geometry and the board frame every module agrees on.
#include "tracker/board.h"

#include <charconv>
#include <cmath>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace edgetrack {
namespace {

// Large enough for any printable board; small enough that corner counts fit the observation's
// uint16 cornerCount and detection stays bounded.
constexpr int kMaxInnerCorners = 200;

template <typename T>
bool parseNumber(std::string_view text, T* value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

}  // namespace

std::optional<BoardSpec> BoardSpec::parse(const std::string& text, std::string* error) {
  const auto fail = [&](std::string message) -> std::optional<BoardSpec> {
    if (error != nullptr) *error = std::move(message);
    return std::nullopt;
  };
  const std::string_view all(text);
  const std::size_t colon = all.find(':');
  const std::size_t cross = all.find_first_of("xX");
  if (colon == std::string_view::npos || cross == std::string_view::npos || cross > colon)
    return fail(fmt::format(
        "board '{}': expected INNERxINNER:SQUARE_M (inner corners, square size in metres), e.g. "
        "9x6:0.005",
        text));
  BoardSpec spec;
  int a = 0;
  int b = 0;
  if (!parseNumber(all.substr(0, cross), &a) ||
      !parseNumber(all.substr(cross + 1, colon - cross - 1), &b))
    return fail(
        fmt::format("board '{}': inner corner counts must be integers, e.g. 9x6:0.005", text));
  if (!parseNumber(all.substr(colon + 1), &spec.squareSizeM))
    return fail(
        fmt::format("board '{}': square size must be a number in metres, e.g. 9x6:0.005", text));
  // The board frame's x runs along the longer side, whichever way round the user wrote it.
  spec.innerCornersX = std::max(a, b);
  spec.innerCornersY = std::min(a, b);
  if (auto e = spec.validate(); !e.empty()) return fail(fmt::format("board '{}': {}", text, e));
  return spec;
}

std::string BoardSpec::validate() const {
  if (!std::isfinite(squareSizeM) || squareSizeM <= 0)
    return fmt::format("square size must be a finite number of metres > 0, got {}", squareSizeM);
  if (innerCornersX < innerCornersY)
    return fmt::format("innerCornersX ({}) must be the longer side, not shorter than Y ({})",
                       innerCornersX, innerCornersY);
  if (innerCornersX < 3 || innerCornersY < 2)
    return fmt::format("needs at least 3x2 inner corners, got {}x{}", innerCornersX, innerCornersY);
  if (innerCornersX > kMaxInnerCorners)
    return fmt::format("at most {} inner corners per side, got {}", kMaxInnerCorners,
                       innerCornersX);
  const int squaresX = innerCornersX + 1;
  const int squaresY = innerCornersY + 1;
  if ((squaresX + squaresY) % 2 == 0) {
    return fmt::format(
        "a board with {}x{} squares ({}x{} inner corners) looks the same rotated by 180 degrees, "
        "so its origin would be ambiguous; use one even and one odd number of squares, e.g. {}x{} "
        "squares ({}x{} inner corners)",
        squaresX, squaresY, innerCornersX, innerCornersY, squaresX + 1, squaresY, innerCornersX + 1,
        innerCornersY);
  }
  return {};
}

std::vector<cv::Point3f> BoardSpec::objectPoints() const {
  std::vector<cv::Point3f> points;
  if (innerCornersX <= 0 || innerCornersY <= 0) return points;
  points.reserve(static_cast<std::size_t>(cornerCount()));
  for (int j = 0; j < innerCornersY; ++j) {
    for (int i = 0; i < innerCornersX; ++i) {
      points.emplace_back(static_cast<float>(i * squareSizeM), static_cast<float>(j * squareSizeM),
                          0.0f);
    }
  }
  return points;
}

}  // namespace edgetrack
