// SPDX-License-Identifier: Apache-2.0
// `edgetrack list-cameras`: the V4L2 and libcamera cameras present, with what each can do.
#include <linux/videodev2.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "capture/libcamera_source.h"
#include "capture/v4l2_device.h"
#include "capture/v4l2_source.h"

namespace edgetrack {
namespace {

const char* controlTypeName(uint32_t type) {
  switch (type) {
    case V4L2_CTRL_TYPE_INTEGER:
      return "int";
    case V4L2_CTRL_TYPE_BOOLEAN:
      return "bool";
    case V4L2_CTRL_TYPE_MENU:
      return "menu";
    case V4L2_CTRL_TYPE_INTEGER_MENU:
      return "intmenu";
    case V4L2_CTRL_TYPE_BUTTON:
      return "button";
    case V4L2_CTRL_TYPE_INTEGER64:
      return "int64";
    case V4L2_CTRL_TYPE_BITMASK:
      return "bitmask";
    case V4L2_CTRL_TYPE_STRING:
      return "string";
    default:
      return "compound";
  }
}

bool streamable(uint32_t fourcc) {
  return fourcc == V4L2_PIX_FMT_GREY || fourcc == V4L2_PIX_FMT_YUYV || fourcc == V4L2_PIX_FMT_MJPEG;
}

void printDevice(const V4l2DeviceEntry& e, bool controls) {
  const V4l2Capability& cap = e.capability;
  std::printf("%s  \"%s\"  driver %s, bus %s%s\n", e.path.c_str(), cap.card.c_str(),
              cap.driver.c_str(), cap.busInfo.c_str(),
              cap.canStreamCapture() ? "" : "  (not a capture node: not usable as a source)");
  for (const std::string& n : e.byIdNames) std::printf("  by-id:   %s\n", n.c_str());
  for (const std::string& n : e.byPathNames) std::printf("  by-path: %s\n", n.c_str());
  if (!cap.canStreamCapture()) return;
  std::string error;
  auto dev = V4l2Device::open(e.path, &error);
  if (!dev) {
    std::printf("  cannot open: %s\n", error.c_str());
    return;
  }
  std::printf("  formats (pixel_format; * = edgetrack streams it):\n");
  for (const V4l2FormatInfo& f : dev->enumerateFormats()) {
    std::printf("   %s %s  %s\n", streamable(f.fourcc) ? "*" : " ",
                fourccToString(f.fourcc).c_str(), f.description.c_str());
    for (const V4l2FrameSize& s : f.sizes) {
      std::string rates;
      for (const V4l2Interval& i : s.intervals) rates += fmt::format(" {:g}", i.fps());
      if (s.stepwise) {
        std::printf("        %dx%d .. %dx%d%s\n", s.minWidth, s.minHeight, s.width, s.height,
                    rates.empty() ? "" : fmt::format("  fps{}", rates).c_str());
      } else {
        std::printf("        %dx%d%s\n", s.width, s.height,
                    rates.empty() ? "" : fmt::format("  fps{}", rates).c_str());
      }
    }
  }
  if (!controls) return;
  std::printf("  controls (name for [source.v4l2.controls]):\n");
  for (const V4l2ControlInfo& c : dev->enumerateControls()) {
    std::string line = fmt::format("    {} ({})", c.key, controlTypeName(c.type));
    if (c.isScalar() && c.type != V4L2_CTRL_TYPE_BUTTON) {
      line += fmt::format(" {}..{}", c.minimum, c.maximum);
      if (c.step > 1) line += fmt::format(" step {}", c.step);
      line += fmt::format(" default {}", c.defaultValue);
      if ((c.flags & V4L2_CTRL_FLAG_WRITE_ONLY) == 0) line += fmt::format(" value {}", c.value);
    }
    if ((c.flags & V4L2_CTRL_FLAG_READ_ONLY) != 0) line += " read-only";
    if ((c.flags & V4L2_CTRL_FLAG_INACTIVE) != 0) line += " inactive";
    for (const auto& [index, name] : c.menu) line += fmt::format("  {}={}", index, name);
    std::printf("%s\n", line.c_str());
  }
}

}  // namespace

CommandRunner addListCamerasCommand(CLI::App& app) {
  auto* sub =
      app.add_subcommand("list-cameras",
                         "list V4L2 and libcamera cameras: driver, card, formats, sizes, rates, "
                         "controls (the names [source.v4l2] accepts)");
  auto device = std::make_shared<std::string>();
  auto noControls = std::make_shared<bool>(false);
  sub->add_option("--device", *device,
                  "only this device: a path, a /dev/v4l/by-id name, or a card name / bus info");
  sub->add_flag("--no-controls", *noControls, "leave out the controls");
  return [device, noControls]() {
    std::vector<V4l2DeviceEntry> devices = listV4l2Devices();
    if (!device->empty()) {
      std::string error;
      const std::string path = resolveV4l2Device(*device, &error);
      if (path.empty()) {
        std::fprintf(stderr, "edgetrack list-cameras: %s\n", error.c_str());
        return kExitRuntime;
      }
      std::erase_if(devices, [&](const V4l2DeviceEntry& e) { return e.path != path; });
    }
    if (devices.empty()) {
      std::printf("V4L2: no video devices (/dev/video*)\n");
    } else {
      for (const V4l2DeviceEntry& e : devices) printDevice(e, !*noControls);
    }
    if (device->empty()) {
      setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);  // its start-up warnings are noise here
      std::string error;
      const std::vector<std::string> ids = listLibcameraCameras(&error);
      if (!error.empty()) {
        std::printf("libcamera: %s\n", error.c_str());
      } else if (ids.empty()) {
        std::printf("libcamera: no cameras\n");
      } else {
        for (const std::string& id : ids) std::printf("libcamera: %s\n", id.c_str());
      }
    }
    return kExitOk;
  };
}

}  // namespace edgetrack
