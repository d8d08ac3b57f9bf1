// `vprbench check EXP.yaml --against results/baselines/EXP/`: runs (or, with --no-run, reads) the cells and
// compares every metric with the committed baselines; exit 1 when one drops by more than the experiment's
// tolerance. `--update` rewrites the baselines.
#include <fmt/format.h>

#include "commands.h"
#include "experiment_flags.h"
#include "report/experiment_report.h"
#include "report/gate.h"
#include "util/log.h"

namespace vpr::cli {

Command CheckCommand() {
  return {"check", "Regression gate: compare an experiment's metrics with committed baselines (exit 1 on a drop)",
          [](CLI::App& sub) -> std::function<int()> {
            auto o = std::make_shared<ExperimentRunOptions>();
            struct Flags {
              std::string file, against;
              bool update = false, no_run = false, all = false;
              double tolerance = -1;
              int jobs = 1;
            };
            auto f = std::make_shared<Flags>();
            sub.add_option("experiment", f->file, "Experiment YAML")->required();
            sub.add_option("--against", f->against, "Baseline folder (result JSON files), e.g. results/baselines/EXP/")->required();
            sub.add_flag("--update", f->update, "Rewrite the baselines with the current results");
            sub.add_flag("--no-run", f->no_run, "Compare the results already in the output folder (do not run)");
            sub.add_flag("--all", f->all, "Print every compared metric, not only the changed ones");
            sub.add_option("--tolerance", f->tolerance, "Largest allowed drop (fraction; default: the experiment's `tolerance`)");
            sub.add_option("--jobs", f->jobs, "Cell groups run side by side");
            AddExperimentFlags(sub, *o);
            return [o, f] {
              o->jobs = f->jobs;
              const ExperimentPlan plan = PlanExperiment(f->file, *o);
              std::vector<nlohmann::ordered_json> results =
                  f->no_run ? report::ReadPlanResults(plan) : RunExperiment(plan, *o).results;
              if (f->update) {
                report::UpdateBaselines(plan, results, f->against);
                fmt::print("check: wrote {} baselines to {}\n", results.size(), f->against);
                return 0;
              }
              const double tol = f->tolerance >= 0 ? f->tolerance : plan.experiment->tolerance;
              const report::GateOutcome g = report::CompareWithBaselines(plan, results, f->against, tol);
              fmt::print("check {} against {} (tolerance {:.2f} points){}:\n\n{}", plan.experiment->name, f->against,
                         100 * tol, plan.stand_in ? " [stand-in]" : "", g.Table(f->all));
              return g.failed() ? 1 : 0;
            };
          }};
}

}  // namespace vpr::cli
