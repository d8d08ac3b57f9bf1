// `vprbench plan EXP.yaml`: expands an experiment without running it: every cell with its label, canonical
// string, whether its result and artefacts exist, and the datasets' missing files.
#include <cstdio>

#include "commands.h"
#include "experiment_flags.h"

namespace vpr::cli {

Command PlanCommand() {
  return {"plan", "Expand an experiment (cells, canonical strings, cached artefacts, missing data) without running it",
          [](CLI::App& sub) -> std::function<int()> {
            auto o = std::make_shared<ExperimentRunOptions>();
            auto file = std::make_shared<std::string>();
            auto check = std::make_shared<bool>(false);
            sub.add_option("experiment", *file, "Experiment YAML (docs/experiments.md)")->required();
            AddExperimentFlags(sub, *o);
            sub.add_flag("--check-data", *check, "Exit 1 when a dataset's files are missing (for `make tables`)");
            return [o, file, check] {
              const ExperimentPlan plan = PlanExperiment(*file, *o);
              std::fputs(plan.Describe().c_str(), stdout);
              return *check && !plan.missing.empty() ? 1 : 0;
            };
          }};
}

}  // namespace vpr::cli
