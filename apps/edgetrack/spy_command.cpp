// SPDX-License-Identifier: Apache-2.0
// edgetrack spy: starts lcm-spy with edgetrack's Java types on the class path, so it decodes them.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"

namespace edgetrack {
namespace {

namespace fs = std::filesystem;

struct SpyOptions {
  std::string url;  // empty: lcm-spy's default (LCM_DEFAULT_URL or udpm://239.255.76.67:7667)
  bool printCommand = false;
};

// The first candidate that exists, or empty.
std::string firstExisting(const std::vector<std::string>& candidates) {
  std::error_code ec;
  for (const std::string& c : candidates) {
    if (!c.empty() && fs::is_regular_file(c, ec)) return c;
  }
  return {};
}

std::string envOr(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::string(v) : std::string();
}

// Where the types jar is, in order: $EDGETRACK_LCMTYPES_JAR; next to an installed program
// (PREFIX/bin/edgetrack -> PREFIX/share/java); next to a program in the build tree
// (BUILD/apps/edgetrack -> BUILD/transport); the configured install location.
std::string findTypesJar() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir = ec ? fs::path() : exe.parent_path();
  return firstExisting({
      envOr("EDGETRACK_LCMTYPES_JAR"),
      dir.empty() ? "" : (dir / "../share/java/edgetrack-lcmtypes.jar").lexically_normal().string(),
      dir.empty() ? "" : (dir / "../transport/edgetrack-lcmtypes.jar").lexically_normal().string(),
      EDGETRACK_INSTALL_JAVA_DIR "/edgetrack-lcmtypes.jar",
  });
}

int run(const SpyOptions& o) {
  const std::string lcmJar =
      firstExisting({envOr("LCM_JAR"), "/usr/share/java/lcm.jar", "/usr/local/share/java/lcm.jar"});
  if (lcmJar.empty()) {
    std::fprintf(stderr,
                 "edgetrack spy: lcm.jar not found (install liblcm-java, or set LCM_JAR)\n");
    return kExitRuntime;
  }
  const std::string typesJar = findTypesJar();
  if (typesJar.empty()) {
    std::fprintf(stderr,
                 "edgetrack spy: edgetrack-lcmtypes.jar not found (looked next to this program, "
                 "in the build tree and in " EDGETRACK_INSTALL_JAVA_DIR
                 "; set "
                 "EDGETRACK_LCMTYPES_JAR)\n");
    return kExitRuntime;
  }
  // lcm-spy draws its plots with jchart2d (Debian: libjchart2d-java); the table of decoded
  // messages works without it.
  const std::string chartJar = firstExisting({"/usr/share/java/jchart2d.jar"});
  std::string classPath = lcmJar + ":" + typesJar;
  if (!chartJar.empty()) classPath += ":" + chartJar;

  // Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 9 and later refuse, so run the class
  // directly with the options that still exist.
  std::vector<std::string> args = {
      "java", "-Djava.net.preferIPv4Stack=true", "-Xmx128m", "-cp", classPath, "lcm.spy.Spy"};
  if (!o.url.empty()) args.push_back("--lcm-url=" + o.url);
  if (o.printCommand) {
    for (std::size_t i = 0; i < args.size(); ++i) {
      std::printf("%s%s", i == 0 ? "" : " ", args[i].c_str());
    }
    std::printf("\n");
    return kExitOk;
  }
  if (chartJar.empty()) {
    std::fprintf(stderr,
                 "edgetrack spy: jchart2d.jar not found: plots will not work "
                 "(apt install libjchart2d-java)\n");
  }
  if (envOr("DISPLAY").empty() && envOr("WAYLAND_DISPLAY").empty()) {
    std::fprintf(stderr,
                 "edgetrack spy: lcm-spy is a graphical program and no display is set (DISPLAY); "
                 "run it on a desktop, over ssh -X, or see README.md \"Watch\"\n");
    return kExitRuntime;
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  execvp(argv[0], argv.data());
  std::fprintf(stderr, "edgetrack spy: cannot run java: %s (install default-jre)\n",
               std::strerror(errno));
  return kExitRuntime;
}

}  // namespace

CommandRunner addSpyCommand(CLI::App& app) {
  auto opts = std::make_shared<SpyOptions>();
  CLI::App* sub = app.add_subcommand(
      "spy", "start lcm-spy with edgetrack's message types, so it decodes every edgetrack channel");
  sub->add_option("--lcm-url", opts->url, "LCM URL to watch (default: lcm-spy's)");
  sub->add_flag("--print-command", opts->printCommand,
                "print the java command line instead of running it");
  return [opts] { return run(*opts); };
}

}  // namespace edgetrack
