// SPDX-License-Identifier: Apache-2.0
// edgetrack: the command-line tool (monitor, pose, render, spy, log2csv, sweep, calibrate,
// extrinsics, view).
#include <map>
#include <string>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "common/heap.h"

namespace edgetrack {
CommandRunner addSweepCommand(CLI::App& app);        // sweep_command.cpp
CommandRunner addCalibrateCommand(CLI::App& app);    // calibrate_command.cpp
CommandRunner addListCamerasCommand(CLI::App& app);  // list_cameras_command.cpp
CommandRunner addPrintTagsCommand(CLI::App& app);    // print_tags_command.cpp
CommandRunner addExtrinsicsCommand(CLI::App& app);   // extrinsics_command.cpp
CommandRunner addViewCommand(CLI::App& app);         // view_command.cpp
}  // namespace edgetrack

int main(int argc, char** argv) {
  using namespace edgetrack;
  configureHeapForFrames();
  CLI::App app{"edgetrack: tools for the edgetrack pose daemon"};
  app.set_version_flag("--version", std::string("edgetrack ") + EDGETRACK_VERSION);
  app.require_subcommand(1);
  std::map<CLI::App*, CommandRunner> runners;
  const auto add = [&](CommandRunner (*adder)(CLI::App&)) {
    CommandRunner r = adder(app);
    runners[app.get_subcommands({}).back()] = std::move(r);
  };
  add(addMonitorCommand);
  add(addPoseCommand);
  add(addRenderCommand);
  add(addBenchCommand);
  add(addSweepCommand);
  add(addCalibrateCommand);
  add(addSpyCommand);
  add(addLog2CsvCommand);
  add(addListCamerasCommand);
  add(addPrintTagsCommand);
  add(addExtrinsicsCommand);
  add(addViewCommand);
  CLI11_PARSE(app, argc, argv);
  for (auto& [sub, run] : runners) {
    if (sub->parsed()) return run();
  }
  return kExitUsage;
}
