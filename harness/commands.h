// The vprbench command-line program: a table of subcommands, each a few lines that parse flags and call the
// libraries. Each subcommand lives in cmd_<name>.cc and registers itself here.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace vpr::cli {

struct Command {
  std::string name;
  std::string help;
  // Adds the subcommand's flags to `sub` and returns the function that runs it (exit code).
  std::function<std::function<int()>(CLI::App& sub)> setup;
};

// All subcommands, in the order `vprbench --help` lists them.
std::vector<Command> AllCommands();

Command InspectCommand();
Command SynthCommand();
Command RunCommand();
Command DatasetsCommand();
Command ReportCommand();
Command PlanCommand();
Command CheckCommand();
Command SubmitCommand();
Command VocabCommand();
Command ShowCommand();

}  // namespace vpr::cli
