// SPDX-License-Identifier: Apache-2.0
// The subcommands of the edgetrack command-line tool.
#pragma once

#include <CLI/CLI.hpp>

namespace edgetrack {

/// Each registers its options on `app` and returns the function to run once parsing succeeded;
/// that function returns the process exit code (apps/common/exit_codes.h).
using CommandRunner = std::function<int()>;

CommandRunner addMonitorCommand(CLI::App& app);
CommandRunner addPoseCommand(CLI::App& app);
CommandRunner addRenderCommand(CLI::App& app);
CommandRunner addBenchCommand(CLI::App& app);
CommandRunner addSpyCommand(CLI::App& app);
CommandRunner addLog2CsvCommand(CLI::App& app);

}  // namespace edgetrack
