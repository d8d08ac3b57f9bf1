#include <csignal>
#include <cstdio>
#include <exception>
#include <map>

#include "commands.h"
#include "util/error.h"
#include "util/log.h"
#include "util/memory.h"

namespace vpr::cli {

std::vector<Command> AllCommands() {
  return {InspectCommand(), SynthCommand(), PlanCommand(), RunCommand(), DatasetsCommand(), ReportCommand(),
          CheckCommand(), VocabCommand(), SubmitCommand(), ShowCommand()};
}

}  // namespace vpr::cli

int main(int argc, char** argv) {
  vpr::KeepFreedMemory();
  // Over the file size limit (ulimit -f), a write fails with EFBIG and gets a clear error naming the file,
  // instead of the process dying of SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"vprbench: reproduce SegVLAD (Revisit Anything, ECCV 2024) from its original cache files"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vprbench " VPRBENCH_VERSION);  // the CMake project version
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only errors and warnings");
  app.add_flag("-v,--verbose", verbose, "Debug output");
  std::map<CLI::App*, std::function<int()>> runners;
  for (const auto& cmd : vpr::cli::AllCommands()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.help);
    runners[sub] = cmd.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  vpr::SetLogLevel(quiet ? vpr::LogLevel::kWarn : (verbose ? vpr::LogLevel::kDebug : vpr::LogLevel::kInfo));
  try {
    for (auto* sub : app.get_subcommands()) return runners.at(sub)();
  } catch (const vpr::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 3;
  }
  return 0;
}
