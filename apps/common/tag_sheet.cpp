// SPDX-License-Identifier: Apache-2.0
// Printable sheets of AprilTags at their exact physical size, as SVG pages.
#include "apps/common/tag_sheet.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

namespace edgetrack {
namespace {

// "+x", "-z", ...: the object axis nearest to `v`.
std::string nearestAxis(const Eigen::Vector3d& v) {
  Eigen::Index i = 0;
  v.cwiseAbs().maxCoeff(&i);
  return fmt::format("{}{}", v[i] >= 0 ? '+' : '-', "xyz"[i]);
}

std::string xmlEscaped(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

std::vector<SheetTag> sheetTagsOf(const TagLayout& layout) {
  std::vector<SheetTag> out;
  for (const BundleTag& t : layout.tags) {
    const Eigen::Matrix3d r = t.tagToObject.orientation.toRotationMatrix();
    // The printed tag's top edge is its -y side; its face looks along -z.
    const std::string up = nearestAxis(-r.col(1));
    const std::string face = nearestAxis(-r.col(2));
    out.push_back({t.tagId, t.sizeM, t.paperM,
                   fmt::format("{} id {} face {} top {}", layout.name.empty() ? "tag" : layout.name,
                               t.tagId, face, up)});
  }
  return out;
}

std::vector<std::string> tagSheetSvg(TagFamily family, int widthAtBorder, int totalWidth,
                                     const CellColour& cell, const std::vector<SheetTag>& tags,
                                     const SheetOptions& o, std::string* error) {
  const double usableW = o.pageWidthMm - 2 * o.marginMm;
  const double usableH = o.pageHeightMm - 2 * o.marginMm;
  const double labelMm = 5.0;
  const int pad = (totalWidth - widthAtBorder) / 2;  // pattern cells outside the sizing square
  std::vector<std::string> pages;
  std::string body;
  double x = 0, y = 0, rowH = 0;
  const auto flush = [&] {
    pages.push_back(fmt::format(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}mm\" height=\"{1}mm\" "
        "viewBox=\"0 0 {0} {1}\" shape-rendering=\"crispEdges\">\n"
        "<!-- edgetrack print-tags: {2} tags; print at 100 % (no \"fit to page\") and measure "
        "the scale bar -->\n"
        "<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#fff\"/>\n"
        "<line x1=\"{3}\" y1=\"{4}\" x2=\"{5}\" y2=\"{4}\" stroke=\"#000\" stroke-width=\"0.3\"/>\n"
        "<text x=\"{3}\" y=\"{6}\" font-family=\"sans-serif\" font-size=\"3\">100 mm</text>\n"
        "{7}</svg>\n",
        o.pageWidthMm, o.pageHeightMm, tagFamilyName(family), o.marginMm,
        o.pageHeightMm - o.marginMm / 2, o.marginMm + 100.0, o.pageHeightMm - o.marginMm / 2 - 1,
        body));
    body.clear();
    x = y = rowH = 0;
  };
  for (const SheetTag& t : tags) {
    const double paper = t.paperM * 1000.0;
    const double cellMm = t.sizeM * 1000.0 / widthAtBorder;
    if (paper > usableW || paper + labelMm > usableH - 8.0) {
      if (error) {
        *error = fmt::format("tag {}: {} mm of paper does not fit on a {} x {} mm page", t.tagId,
                             paper, o.pageWidthMm, o.pageHeightMm);
      }
      return {};
    }
    if (x > 0 && x + paper > usableW) {
      x = 0;
      y += rowH + o.gapMm;
      rowH = 0;
    }
    if (y + paper + labelMm > usableH - 8.0) flush();  // 8 mm kept for the scale bar
    const double px = o.marginMm + x, py = o.marginMm + y;
    // The pattern is centred on its paper square.
    const double ox = px + (paper - totalWidth * cellMm) / 2;
    const double oy = py + (paper - totalWidth * cellMm) / 2;
    body += fmt::format("<g id=\"tag-{}\">\n", t.tagId);
    body += fmt::format(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#bbb\" "
        "stroke-width=\"0.1\"/>\n",
        px, py, paper, paper);
    for (int row = 0; row < totalWidth; ++row) {
      // Runs of black cells in a row as one rectangle: no seams between neighbours.
      int col = 0;
      while (col < totalWidth) {
        if (cell(t.tagId, col - pad, row - pad)) {
          ++col;
          continue;
        }
        int end = col;
        while (end < totalWidth && !cell(t.tagId, end - pad, row - pad)) ++end;
        body += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#000\"/>\n",
                            ox + col * cellMm, oy + row * cellMm, (end - col) * cellMm, cellMm);
        col = end;
      }
    }
    body += fmt::format(
        "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"2.5\">{} ({} {} "
        "mm)</text>\n"
        "</g>\n",
        px, py + paper + 3.5, xmlEscaped(t.caption), tagFamilyName(family), t.sizeM * 1000.0);
    x += std::max(paper, 40.0) + o.gapMm;
    rowH = std::max(rowH, paper + labelMm);
  }
  if (!body.empty()) flush();
  return pages;
}

}  // namespace edgetrack
