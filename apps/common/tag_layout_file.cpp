// SPDX-License-Identifier: Apache-2.0
// Tagged-object layout files (TOML): which tags an object carries and where.
#include "apps/common/tag_layout_file.h"

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <toml.hpp>

#include "common/toml_reader.h"

namespace edgetrack {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

BundleTag readTag(TomlTableReader& r, const toml::value& at, TagFamily family) {
  BundleTag t;
  if (r.find("id") == nullptr) r.fail(at, "id", "is required");
  r.getInt("id", t.tagId, 0, tagFamilyIdCount(family) - 1);
  if (r.find("size_m") == nullptr) r.fail(at, "size_m", "is required");
  r.getDouble("size_m", t.sizeM, 0.0, 10.0, true);
  t.paperM = t.sizeM * tagFamilyPrintedRatio(family);
  r.getDouble("paper_m", t.paperM, t.sizeM, 10.0);
  std::array<double, 3> position{};
  if (r.find("position_m") == nullptr) r.fail(at, "position_m", "is required");
  r.getArray("position_m", position, -100.0, 100.0);
  t.tagToObject.positionM = Eigen::Vector3d(position[0], position[1], position[2]);
  const toml::value* q = r.find("rotation_wxyz");
  const toml::value* rpy = r.find("rotation_rpy_deg");
  if (q != nullptr && rpy != nullptr) {
    r.fail(*rpy, "rotation_rpy_deg", "give rotation_wxyz or rotation_rpy_deg, not both");
  }
  if (q != nullptr) {
    std::array<double, 4> wxyz{};
    r.getArray("rotation_wxyz", wxyz, -1.0, 1.0);
    const Eigen::Quaterniond quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    if (std::abs(quat.norm() - 1.0) > 1e-3) {
      r.fail(*q, "rotation_wxyz",
             fmt::format("must be a unit quaternion, its norm is {}", quat.norm()));
    }
    t.tagToObject.orientation = quat.normalized();
  } else if (rpy != nullptr) {
    std::array<double, 3> deg{};
    r.getArray("rotation_rpy_deg", deg, -360.0, 360.0);
    t.tagToObject.orientation = Eigen::AngleAxisd(deg[2] * kDegToRad, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(deg[1] * kDegToRad, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(deg[0] * kDegToRad, Eigen::Vector3d::UnitX());
  } else {
    r.fail(at, "rotation_wxyz", "a tag needs its orientation: rotation_wxyz or rotation_rpy_deg");
  }
  r.finish();
  return t;
}

TagLayout readLayout(const toml::value& root, const std::string& file) {
  TomlTableReader top(root, "", file);
  TagLayout layout;
  top.getString("name", layout.name);
  std::string family = tagFamilyName(layout.family);
  top.getString("family", family, {"tag36h11", "tagStandard41h12", "tag25h9", "tag16h5"});
  layout.family = *tagFamilyFromName(family);
  const toml::value* cube = top.find("cube");
  const toml::value* tags = top.find("tag");
  if ((cube == nullptr) == (tags == nullptr)) {
    top.fail(root, "tag", "a layout needs either a [cube] table or [[tag]] tables (not both)");
  }
  if (cube != nullptr) {
    TomlTableReader c(*cube, "cube", file);
    double edge = 0, tagSize = 0;
    int firstId = 0;
    if (c.find("edge_m") == nullptr) c.fail(*cube, "edge_m", "is required");
    if (c.find("tag_size_m") == nullptr) c.fail(*cube, "tag_size_m", "is required");
    c.getDouble("edge_m", edge, 0.0, 10.0, true);
    c.getDouble("tag_size_m", tagSize, 0.0, edge);
    if (!(tagSize > 0)) c.fail(*c.find("tag_size_m"), "tag_size_m", "must be > 0");
    c.getInt("first_id", firstId, 0, tagFamilyIdCount(layout.family) - 6);
    c.finish();
    const std::string name = layout.name;
    layout = cubeLayout(name, layout.family, edge, tagSize, firstId);
  } else {
    if (!tags->is_array()) top.fail(*tags, "tag", "must be an array of tables ([[tag]])");
    top.getDouble("cube_edge_m", layout.cubeEdgeM, 0.0, 10.0);
    const auto& arr = tags->as_array();
    for (std::size_t i = 0; i < arr.size(); ++i) {
      TomlTableReader r(arr[i], fmt::format("tag[{}]", i), file);
      layout.tags.push_back(readTag(r, arr[i], layout.family));
    }
  }
  top.finish();
  if (const std::string e = validateLayout(layout); !e.empty()) {
    top.fail(cube != nullptr ? *cube : *tags, cube != nullptr ? "cube" : "tag", e);
  }
  return layout;
}

}  // namespace

std::optional<TagLayout> parseTagLayout(const std::string& text, const std::string& name,
                                        std::string* error) {
  return parseTomlText(text, name, error,
                       [&](const toml::value& root) { return readLayout(root, name); });
}

std::optional<TagLayout> loadTagLayout(const std::string& path, std::string* error) {
  std::string text;
  if (!readTextFile(path, &text, error)) return std::nullopt;
  return parseTagLayout(text, path, error);
}

std::string formatTagLayout(const TagLayout& layout) {
  std::string out =
      fmt::format("name = \"{}\"\nfamily = \"{}\"\n", layout.name, tagFamilyName(layout.family));
  if (layout.cubeEdgeM > 0) out += fmt::format("cube_edge_m = {}\n", layout.cubeEdgeM);
  for (const BundleTag& t : layout.tags) {
    const Eigen::Quaterniond& q = t.tagToObject.orientation;
    const Eigen::Vector3d& p = t.tagToObject.positionM;
    // {} prints the shortest form that reads back to the same double.
    out += fmt::format(
        "\n[[tag]]\nid = {}\nsize_m = {}\npaper_m = {}\nposition_m = [{}, {}, {}]\n"
        "rotation_wxyz = [{}, {}, {}, {}]\n",
        t.tagId, t.sizeM, t.paperM, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z());
  }
  return out;
}

}  // namespace edgetrack
