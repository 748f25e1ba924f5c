// SPDX-License-Identifier: Apache-2.0
// One V4L2 video device node: its ioctls, formats, controls, and how to find it by name.
#include "capture/v4l2_device.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace edgetrack {
namespace {

std::string fixedString(const uint8_t* s, std::size_t n) {
  return std::string(reinterpret_cast<const char*>(s),
                     strnlen(reinterpret_cast<const char*>(s), n));
}

bool iequals(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::vector<V4l2Interval> enumerateIntervals(const V4l2Device& dev, uint32_t fourcc, int width,
                                             int height) {
  std::vector<V4l2Interval> out;
  for (uint32_t i = 0; i < 64; ++i) {
    v4l2_frmivalenum e{};
    e.index = i;
    e.pixel_format = fourcc;
    e.width = static_cast<uint32_t>(width);
    e.height = static_cast<uint32_t>(height);
    if (dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &e) < 0) break;
    if (e.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      out.push_back({e.discrete.numerator, e.discrete.denominator});
    } else {
      // Continuous or stepwise: the fastest and the slowest say enough.
      out.push_back({e.stepwise.min.numerator, e.stepwise.min.denominator});
      out.push_back({e.stepwise.max.numerator, e.stepwise.max.denominator});
      break;
    }
  }
  return out;
}

}  // namespace

bool V4l2Capability::canStreamCapture() const {
  return (deviceCaps & V4L2_CAP_VIDEO_CAPTURE) != 0 && (deviceCaps & V4L2_CAP_STREAMING) != 0;
}

bool V4l2ControlInfo::isScalar() const {
  switch (type) {
    case V4L2_CTRL_TYPE_INTEGER:
    case V4L2_CTRL_TYPE_BOOLEAN:
    case V4L2_CTRL_TYPE_MENU:
    case V4L2_CTRL_TYPE_INTEGER_MENU:
    case V4L2_CTRL_TYPE_INTEGER64:
    case V4L2_CTRL_TYPE_BITMASK:
    case V4L2_CTRL_TYPE_BUTTON:
      return (flags & V4L2_CTRL_FLAG_HAS_PAYLOAD) == 0;
    default:
      return false;
  }
}

std::unique_ptr<V4l2Device> V4l2Device::open(const std::string& path, std::string* error,
                                             int* errnoOut) {
  const auto failWith = [&](int err, const std::string& why) -> std::unique_ptr<V4l2Device> {
    if (error) *error = path + ": " + why;
    if (errnoOut) *errnoOut = err;
    return nullptr;
  };
  UniqueFd fd(::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
  if (!fd.isValid()) {
    const int err = -errno;
    return failWith(err, std::string("cannot open: ") + std::strerror(-err));
  }
  std::unique_ptr<V4l2Device> dev(new V4l2Device(std::move(fd), path));
  v4l2_capability cap{};
  if (const int rc = dev->ioctl(VIDIOC_QUERYCAP, &cap); rc < 0) {
    return failWith(rc, rc == -ENOTTY ? "not a V4L2 device"
                                      : std::string("VIDIOC_QUERYCAP: ") + std::strerror(-rc));
  }
  dev->capability_.driver = fixedString(cap.driver, sizeof(cap.driver));
  dev->capability_.card = fixedString(cap.card, sizeof(cap.card));
  dev->capability_.busInfo = fixedString(cap.bus_info, sizeof(cap.bus_info));
  dev->capability_.deviceCaps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if (errnoOut) *errnoOut = 0;
  return dev;
}

int V4l2Device::ioctl(unsigned long request, void* arg) const {
  int rc;
  do {
    rc = ::ioctl(fd_.get(), request, arg);
  } while (rc < 0 && errno == EINTR);
  return rc < 0 ? -errno : rc;
}

std::vector<V4l2FormatInfo> V4l2Device::enumerateFormats() const {
  std::vector<V4l2FormatInfo> out;
  for (uint32_t i = 0; i < 256; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (ioctl(VIDIOC_ENUM_FMT, &d) < 0) break;
    V4l2FormatInfo f;
    f.fourcc = d.pixelformat;
    f.description = fixedString(d.description, sizeof(d.description));
    f.compressed = (d.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
    for (uint32_t j = 0; j < 256; ++j) {
      v4l2_frmsizeenum s{};
      s.index = j;
      s.pixel_format = d.pixelformat;
      if (ioctl(VIDIOC_ENUM_FRAMESIZES, &s) < 0) break;
      V4l2FrameSize size;
      if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        size.width = static_cast<int>(s.discrete.width);
        size.height = static_cast<int>(s.discrete.height);
        size.intervals = enumerateIntervals(*this, d.pixelformat, size.width, size.height);
        f.sizes.push_back(std::move(size));
      } else {
        size.stepwise = true;
        size.minWidth = static_cast<int>(s.stepwise.min_width);
        size.minHeight = static_cast<int>(s.stepwise.min_height);
        size.width = static_cast<int>(s.stepwise.max_width);
        size.height = static_cast<int>(s.stepwise.max_height);
        f.sizes.push_back(std::move(size));
        break;
      }
    }
    out.push_back(std::move(f));
  }
  return out;
}

std::vector<V4l2ControlInfo> V4l2Device::enumerateControls() const {
  std::vector<V4l2ControlInfo> out;
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  while (ioctl(VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    const uint32_t id = q.id;
    if (q.type != V4L2_CTRL_TYPE_CTRL_CLASS && (q.flags & V4L2_CTRL_FLAG_DISABLED) == 0) {
      V4l2ControlInfo c;
      c.id = id;
      c.name = fixedString(reinterpret_cast<const uint8_t*>(q.name), sizeof(q.name));
      c.key = controlKey(c.name);
      c.type = q.type;
      c.minimum = q.minimum;
      c.maximum = q.maximum;
      c.step = static_cast<int64_t>(q.step);
      c.defaultValue = q.default_value;
      c.flags = q.flags;
      if (c.isScalar() && (c.flags & V4L2_CTRL_FLAG_WRITE_ONLY) == 0) getControl(id, &c.value);
      if (c.type == V4L2_CTRL_TYPE_MENU || c.type == V4L2_CTRL_TYPE_INTEGER_MENU) {
        for (int64_t m = q.minimum; m <= q.maximum && m - q.minimum < 256; ++m) {
          v4l2_querymenu qm{};
          qm.id = id;
          qm.index = static_cast<uint32_t>(m);
          if (ioctl(VIDIOC_QUERYMENU, &qm) < 0) continue;
          c.menu.emplace_back(m, c.type == V4L2_CTRL_TYPE_MENU
                                     ? fixedString(qm.name, sizeof(qm.name))
                                     : std::to_string(qm.value));
        }
      }
      out.push_back(std::move(c));
    }
    q = v4l2_query_ext_ctrl{};
    q.id = id | V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  }
  return out;
}

int V4l2Device::findControl(const std::string& name, V4l2ControlInfo* out) const {
  const std::string key = controlKey(name);
  for (V4l2ControlInfo& c : enumerateControls()) {
    if (iequals(c.name, name) || c.key == key) {
      if (out) *out = std::move(c);
      return 0;
    }
  }
  return -ENOENT;
}

int V4l2Device::setControl(uint32_t id, int64_t value) const {
  v4l2_query_ext_ctrl q{};
  q.id = id;
  if (const int rc = ioctl(VIDIOC_QUERY_EXT_CTRL, &q); rc < 0) return rc;
  v4l2_ext_control c{};
  c.id = id;
  // value and value64 share storage: write the one the control's type reads.
  if (q.type == V4L2_CTRL_TYPE_INTEGER64) {
    c.value64 = value;
  } else {
    if (value > INT32_MAX || value < INT32_MIN) return -ERANGE;
    c.value = static_cast<int32_t>(value);
  }
  v4l2_ext_controls cs{};
  cs.which = V4L2_CTRL_WHICH_CUR_VAL;
  cs.count = 1;
  cs.controls = &c;
  return ioctl(VIDIOC_S_EXT_CTRLS, &cs);
}

int V4l2Device::getControl(uint32_t id, int64_t* value) const {
  v4l2_query_ext_ctrl q{};
  q.id = id;
  if (const int rc = ioctl(VIDIOC_QUERY_EXT_CTRL, &q); rc < 0) return rc;
  v4l2_ext_control c{};
  c.id = id;
  v4l2_ext_controls cs{};
  cs.which = V4L2_CTRL_WHICH_CUR_VAL;
  cs.count = 1;
  cs.controls = &c;
  if (const int rc = ioctl(VIDIOC_G_EXT_CTRLS, &cs); rc < 0) return rc;
  *value = q.type == V4L2_CTRL_TYPE_INTEGER64 ? c.value64 : c.value;
  return 0;
}

std::string fourccToString(uint32_t fourcc) {
  std::string s(4, '.');
  for (int i = 0; i < 4; ++i) {
    const char ch = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    if (std::isprint(static_cast<unsigned char>(ch))) s[i] = ch;
  }
  return s;
}

uint32_t fourccFromString(const std::string& code) {
  if (code.size() != 4) return 0;
  return v4l2_fourcc(code[0], code[1], code[2], code[3]);
}

std::string controlKey(const std::string& name) {
  std::string out;
  bool pendingSep = false;
  for (const char ch : name) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (std::isalnum(u)) {
      if (pendingSep && !out.empty()) out += '_';
      pendingSep = false;
      out += static_cast<char>(std::tolower(u));
    } else {
      pendingSep = true;
    }
  }
  return out;
}

std::vector<V4l2DeviceEntry> listV4l2Devices(const std::string& devDir) {
  namespace fs = std::filesystem;
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(devDir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) != 0 || name.size() == 5) continue;
    const std::string digits = name.substr(5);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return std::isdigit(c); }))
      continue;
    nodes.emplace_back(std::stoi(digits), e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  const auto linksTo = [&](const std::string& dir, const std::string& target) {
    std::vector<std::string> names;
    std::error_code lec;
    for (const auto& e : fs::directory_iterator(devDir + "/v4l/" + dir, lec)) {
      std::error_code cec;
      if (fs::equivalent(e.path(), target, cec)) names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  };
  std::vector<V4l2DeviceEntry> out;
  for (const auto& [n, path] : nodes) {
    std::string error;
    auto dev = V4l2Device::open(path, &error);
    if (!dev) continue;
    V4l2DeviceEntry entry;
    entry.path = path;
    entry.capability = dev->capability();
    entry.byIdNames = linksTo("by-id", path);
    entry.byPathNames = linksTo("by-path", path);
    out.push_back(std::move(entry));
  }
  return out;
}

std::string resolveV4l2Device(const std::string& spec, std::string* error,
                              const std::string& devDir) {
  namespace fs = std::filesystem;
  const auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return std::string();
  };
  if (spec.empty()) return fail("no V4L2 device named (give a path, a by-id name or a card name)");
  if (spec.front() == '/') {
    std::error_code ec;
    if (!fs::exists(spec, ec)) return fail(spec + ": no such device");
    // by-id names are symlinks; the kernel's own name is what list-cameras shows.
    const fs::path real = fs::canonical(spec, ec);
    return ec ? spec : real.string();
  }
  for (const char* dir : {"/v4l/by-id/", "/v4l/by-path/"}) {
    const std::string p = devDir + dir + spec;
    std::error_code ec;
    if (fs::exists(p, ec)) {
      const fs::path real = fs::canonical(p, ec);
      return ec ? p : real.string();
    }
  }
  std::vector<std::string> matches;
  std::string present;
  for (const V4l2DeviceEntry& e : listV4l2Devices(devDir)) {
    if (!e.capability.canStreamCapture()) continue;
    present += "\n  " + e.path + ": card \"" + e.capability.card + "\", bus \"" +
               e.capability.busInfo + "\"";
    if (iequals(e.capability.card, spec) || e.capability.busInfo == spec) {
      matches.push_back(e.path);
    }
  }
  if (matches.size() == 1) return matches.front();
  if (present.empty()) present = " none";
  if (matches.empty()) {
    return fail("no V4L2 capture device matches \"" + spec +
                "\" by path, by-id name, card or bus info; present:" + present);
  }
  return fail("\"" + spec + "\" matches " + std::to_string(matches.size()) +
              " capture devices; name one by path or by-id instead:" + present);
}

}  // namespace edgetrack
