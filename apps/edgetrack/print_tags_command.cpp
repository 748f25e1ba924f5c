// SPDX-License-Identifier: Apache-2.0
// edgetrack print-tags: printable SVG sheets of single tags or of a tagged object's tags.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apps/common/exit_codes.h"
#include "apps/common/tag_layout_file.h"
#include "apps/common/tag_sheet.h"
#include "apps/edgetrack/commands.h"
#include "tracker/apriltag_family.h"

namespace edgetrack {
namespace {

struct PrintOptions {
  std::string layoutPath;
  std::string family = "tag36h11";
  std::string ids;  // "3" or "0-5"
  double sizeMm = 50.0;
  std::string page = "a4";
  std::string out;
};

int fail(int code, const std::string& message) {
  std::fprintf(stderr, "edgetrack print-tags: %s\n", message.c_str());
  return code;
}

int runPrint(const PrintOptions& o) {
  TagLayout layout;
  std::vector<SheetTag> tags;
  if (!o.layoutPath.empty()) {
    if (!o.ids.empty()) return fail(kExitUsage, "give --layout or --ids, not both");
    std::string error;
    auto loaded = loadTagLayout(o.layoutPath, &error);
    if (!loaded) return fail(kExitConfig, error);
    layout = std::move(*loaded);
    tags = sheetTagsOf(layout);
  } else {
    const auto family = tagFamilyFromName(o.family);
    if (!family) return fail(kExitUsage, fmt::format("--family: unknown family \"{}\"", o.family));
    layout.family = *family;
    int first = 0, last = 0;
    char dash = 0;
    const int n = std::sscanf(o.ids.c_str(), "%d%c%d", &first, &dash, &last);
    if (n == 1) {
      last = first;
    } else if (n != 3 || dash != '-') {
      return fail(kExitUsage, "--ids: give an id (\"3\") or a range (\"0-5\")");
    }
    if (first < 0 || last < first || last >= tagFamilyIdCount(*family)) {
      return fail(kExitUsage,
                  fmt::format("--ids: {} has ids 0..{}", o.family, tagFamilyIdCount(*family) - 1));
    }
    if (!(o.sizeMm > 0)) return fail(kExitUsage, "--size-mm must be > 0");
    for (int id = first; id <= last; ++id) {
      const double size = o.sizeMm / 1000.0;
      tags.push_back(
          {id, size, size * tagFamilyPrintedRatio(*family), fmt::format("{} id {}", o.family, id)});
    }
  }
  const auto handle = TagFamilyHandle::create(layout.family);
  if (!handle) return fail(kExitRuntime, "libapriltag does not provide this family");
  SheetOptions sheet;
  if (o.page == "letter") {
    sheet.pageWidthMm = 215.9;
    sheet.pageHeightMm = 279.4;
  }
  std::string error;
  const auto pages = tagSheetSvg(
      layout.family, handle->widthAtBorder(), handle->totalWidth(),
      [&](int id, int cx, int cy) { return handle->cellWhite(id, cx, cy); }, tags, sheet, &error);
  if (pages.empty()) return fail(kExitDataError, error);
  const std::filesystem::path out(o.out);
  for (std::size_t i = 0; i < pages.size(); ++i) {
    std::filesystem::path file = out;
    if (pages.size() > 1) {
      file.replace_filename(
          fmt::format("{}-{}{}", out.stem().string(), i + 1, out.extension().string()));
    }
    std::ofstream f(file, std::ios::binary);
    f << pages[i];
    if (!f.good()) return fail(kExitRuntime, fmt::format("{}: cannot write", file.string()));
    std::printf("%s\n", file.c_str());
  }
  return kExitOk;
}

}  // namespace

CommandRunner addPrintTagsCommand(CLI::App& app) {
  auto options = std::make_shared<PrintOptions>();
  CLI::App* sub = app.add_subcommand(
      "print-tags", "write printable SVG sheets of AprilTags at their exact size (print at 100 %)");
  sub->add_option("--layout", options->layoutPath, "a tagged object's layout file (all its tags)");
  sub->add_option("--family", options->family, "tag family for --ids")->capture_default_str();
  sub->add_option("--ids", options->ids, "tag id or range, e.g. 0-5");
  sub->add_option("--size-mm", options->sizeMm, "tag size for --ids (the black square's edge)")
      ->capture_default_str();
  sub->add_option("--page", options->page, "page size")
      ->check(CLI::IsMember({"a4", "letter"}))
      ->capture_default_str();
  sub->add_option("-o,--out", options->out, "SVG file (pages after the first get -2, -3, ...)")
      ->required();
  return [options] {
    if (options->layoutPath.empty() && options->ids.empty()) {
      return fail(kExitUsage, "give --layout FILE or --ids N[-M]");
    }
    return runPrint(*options);
  };
}

}  // namespace edgetrack
