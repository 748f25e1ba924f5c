// SPDX-License-Identifier: Apache-2.0
// edgetrack sweep: runs a test-bed preset and writes its CSV, summary, target checks and plots.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "testbed/preset.h"
#include "testbed/sweep_report.h"
#include "testbed/sweep_runner.h"

namespace edgetrack {
namespace {

using namespace testbed;

struct SweepOptions {
  std::string preset;
  std::string presetFile;
  std::string profile;
  std::string outDir;
  int jobs = 2;
  double timeoutS = 0;
  std::vector<int> positions;
  bool check = false;
  bool plot = false;
  bool list = false;
  std::string plotScript;  // empty: findPlotScript()
};

// Where tools/plot_sweep.py is, in order: next to an installed program (PREFIX/bin/edgetrack ->
// PREFIX/share/edgetrack); the configured install location; the source tree this was built from.
// Empty if none exists.
std::string findPlotScript() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
  if (!ec) {
    candidates.push_back(
        (exe.parent_path() / "../share/edgetrack/plot_sweep.py").lexically_normal());
  }
  candidates.emplace_back(EDGETRACK_INSTALL_DATA_DIR "/edgetrack/plot_sweep.py");
  candidates.emplace_back(EDGETRACK_SOURCE_DIR "/tools/plot_sweep.py");
  for (const fs::path& c : candidates) {
    if (fs::is_regular_file(c, ec)) return c.string();
  }
  return {};
}

// A bar with the time left on a terminal; nothing otherwise (logs and CI stay clean).
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void update(std::size_t done, std::size_t total) {
    if (!enabled_) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (done < total && elapsed - lastDraw_ < 0.1) return;
    lastDraw_ = elapsed;
    const double f = total > 0 ? static_cast<double>(done) / total : 1;
    constexpr int kWidth = 40;
    const int filled = static_cast<int>(f * kWidth);
    const double left = done > 0 ? elapsed * (total - done) / done : 0;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu %3.0f %%  %5.0f s elapsed, %s  ",
                 std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(), done,
                 total, 100 * f, elapsed,
                 done > 0 ? fmt::format("ETA {:.0f} s", left).c_str() : "ETA ?");
    if (done == total) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
  double lastDraw_ = -1;
};

int runPlot(const std::string& script, const std::string& dir) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    ::execl("/usr/bin/python3", "python3", script.c_str(), dir.c_str(),
            static_cast<char*>(nullptr));
    std::fprintf(stderr, "edgetrack sweep: cannot run /usr/bin/python3\n");
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int runSweepCommand(const SweepOptions& o) {
  if (o.list) {
    for (const std::string& name : builtinPresetNames()) {
      std::string error;
      const auto p = builtinPreset(name, &error);
      std::printf("%-16s %s\n", name.c_str(), p ? p->description.c_str() : error.c_str());
    }
    return kExitOk;
  }
  if (o.preset.empty() == o.presetFile.empty()) {
    std::fprintf(stderr,
                 "edgetrack sweep: give exactly one of --preset NAME or --preset-file FILE "
                 "(--list shows the names)\n");
    return kExitUsage;
  }
  std::string error;
  auto preset =
      o.preset.empty() ? loadPresetFile(o.presetFile, &error) : builtinPreset(o.preset, &error);
  if (!preset) {
    std::fprintf(stderr, "edgetrack sweep: %s\n", error.c_str());
    return kExitConfig;
  }
  if (!o.profile.empty()) {
    preset->profile = o.profile;
    preset->realism = realismProfile(o.profile);
  }
  if (o.timeoutS > 0) preset->solveTimeoutS = o.timeoutS;
  if (!o.positions.empty() && !overridePositions(*preset, o.positions[0], o.positions[1])) {
    std::fprintf(stderr, "edgetrack sweep: --positions takes two counts from 1 to 100\n");
    return kExitUsage;
  }
  const auto board = BoardSpec::parse(preset->boardText, &error);
  const CameraModel camera = presetCamera(*preset);
  const std::vector<Sample> samples = expandPreset(*preset, camera, *board);
  const std::string outDir =
      o.outDir.empty() ? fmt::format("sweep-{}-{}", preset->name, preset->profile) : o.outDir;
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (ec) {
    std::fprintf(stderr, "edgetrack sweep: %s: %s\n", outDir.c_str(), ec.message().c_str());
    return kExitRuntime;
  }
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  if (tty) {
    std::fprintf(stderr, "%s (%s): %zu samples, %d workers\n", preset->name.c_str(),
                 preset->profile.c_str(), samples.size(), o.jobs);
  }
  Progress progress(tty);
  RunOptions run;
  run.jobs = o.jobs;
  run.progress = [&](std::size_t done, std::size_t total) { progress.update(done, total); };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<SampleResult> results;
  if (runSweep(*preset, samples, run, results, &error) != 0) {
    std::fprintf(stderr, "edgetrack sweep: %s\n", error.c_str());
    return kExitRuntime;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto points = summarise(samples, results, preset->targets.flipAngleDeg);
  const auto checks = checkTargets(*preset, samples, results, points);
  const std::filesystem::path dir(outDir);
  if (!writeSamplesCsv((dir / "samples.csv").string(), *preset, samples, results, &error) ||
      !writeSummaryCsv((dir / "summary.csv").string(), points, &error)) {
    std::fprintf(stderr, "edgetrack sweep: %s\n", error.c_str());
    return kExitRuntime;
  }
  const std::string header =
      fmt::format("# {} ({} profile): {} samples in {:.1f} s with {} workers{}\n\n{}\n\n",
                  preset->name, preset->profile, samples.size(), seconds, o.jobs,
                  preset->sequence ? " (continuous sequences: one tracker instance per sequence)"
                                   : " (independent frames: the tracker reset before each)",
                  preset->description);
  std::string table = formatSummary(*preset, points);
  if (const std::string views = formatViewAngles(samples, results); !views.empty()) {
    table += "\n" + views;
  }
  if (const std::string times = formatSolveTimes(results); !times.empty()) {
    table += "\n" + times;
  }
  if (const std::string honest = formatCovarianceCheck(points); !honest.empty()) {
    table += "\n" + honest;
  }
  if (const std::string bound = formatBoundCheck(points); !bound.empty()) {
    table += "\n" + bound;
  }
  const std::string targetText = formatChecks(checks);
  std::ofstream((dir / "summary.md").string()) << header << table << "\n" << targetText;
  std::ofstream((dir / "targets.txt").string()) << targetText;
  std::printf("%s%s\n%s", header.c_str(), table.c_str(), targetText.c_str());
  std::printf("wrote %s/samples.csv, summary.csv, summary.md, targets.txt\n", outDir.c_str());
  if (o.plot) {
    const std::string script = o.plotScript.empty() ? findPlotScript() : o.plotScript;
    if (script.empty()) {
      std::fprintf(stderr,
                   "edgetrack sweep: plot_sweep.py not found (looked in ../share/edgetrack next to "
                   "this program, %s/edgetrack and %s/tools; give --plot-script)\n",
                   EDGETRACK_INSTALL_DATA_DIR, EDGETRACK_SOURCE_DIR);
      return kExitRuntime;
    }
    const int rc = runPlot(script, outDir);
    if (rc != 0) {
      std::fprintf(stderr, "edgetrack sweep: plotting failed (%s exited %d)\n", script.c_str(), rc);
      return kExitRuntime;
    }
  }
  bool allMet = true;
  for (const auto& c : checks) allMet = allMet && c.met;
  if (o.check && !allMet) {
    std::fprintf(stderr, "edgetrack sweep: %s missed a target (see above)\n", preset->name.c_str());
    return kExitRuntime;
  }
  return kExitOk;
}

}  // namespace

CommandRunner addSweepCommand(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "run a test-bed preset: render poses with exact truth, solve them, write the "
      "errors (CSV), a summary per sweep point, the target checks and plots");
  sub->add_option("-p,--preset", o->preset, "a built-in preset (--list shows them)");
  sub->add_option("-f,--preset-file", o->presetFile, "a preset file (TOML, see presets/)");
  sub->add_option("--profile", o->profile, "override the preset's profile")
      ->check(CLI::IsMember({"clean", "realistic"}));
  sub->add_option("-o,--out", o->outDir, "output folder (default sweep-NAME-PROFILE)");
  sub->add_option("-j,--jobs", o->jobs, "worker processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  sub->add_option("--timeout-s", o->timeoutS,
                  "per-sample solve limit in seconds (default: the preset's)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--positions", o->positions,
                  "board centres across the frame, X,Y (default: the preset's)")
      ->expected(2)
      ->delimiter(',');
  sub->add_flag("--check", o->check, "exit 1 if any of the preset's targets is missed");
  sub->add_flag("--plot", o->plot, "write PNG plots with tools/plot_sweep.py (matplotlib)");
  sub->add_option("--plot-script", o->plotScript,
                  "the plotting script (default: plot_sweep.py in share/edgetrack of the install, "
                  "else the source tree's tools/)");
  sub->add_flag("--list", o->list, "list the built-in presets");
  return [o] { return runSweepCommand(*o); };
}

}  // namespace edgetrack
