// `vprbench run CONFIG.yaml`: one dataset, a base pipeline configuration and optional labelled variants;
// one JSON result per cell, a Recall@K table at the end. Finished cells are not recomputed. An experiment
// file (docs/experiments.md) runs all its cells (--jobs, --stand-in) and writes its report to <out>/report.
#include <cstdio>
#include <map>
#include <optional>

#include "commands.h"
#include "experiment/config.h"
#include "experiment/run_file.h"
#include "experiment_flags.h"
#include "report/experiment_report.h"
#include "experiment/locks.h"
#include "experiment/shard.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr::cli {
namespace {

int ShardDone(const Shard& s, const ShardReport& r) {
  LogInfo("shard {}/{}: done: computed {} of the {} units left, {} of its own done by other pieces, waited {:.1f} s",
          s.index, s.count, r.computed, r.units, r.done_by_others, r.waited_seconds);
  return 0;
}

int RunExperimentFile(const RunFileOptions& o, ExperimentRunOptions& e, bool no_report, const std::string& shard) {
  e.data_root = o.data_root, e.vocab_root = o.vocab_root, e.datasets_dir = o.datasets_dir;
  e.out = o.out, e.work_dir = o.work_dir, e.threads = o.threads, e.overrides = o.overrides;
  e.only = o.only, e.force = o.force, e.max_memory = o.max_memory;
  const fs::path out_dir = ExperimentOutDir(o.config, e);
  const std::string command = "vprbench run " + o.config + (shard.empty() ? "" : " --shard " + shard);
  if (!shard.empty()) {
    const Shard s = ParseShard(shard);
    const RunLock run_lock = RunLock::Acquire(out_dir, RunLock::Mode::kShared, command);
    // Planning may write the stand-in worlds: one piece at a time, so they are written once.
    std::optional<ExperimentPlan> plan;
    {
      const FileLock lock = FileLock::Acquire(fs::path(o.out.empty() ? "results" : o.out) / ".vprbench-plan.lock");
      plan.emplace(PlanExperiment(o.config, e));
    }
    return ShardDone(s, RunShard(ExperimentShardWork(*plan, e), s));
  }
  const RunLock run_lock = RunLock::Acquire(out_dir, RunLock::Mode::kExclusive, command);
  const ExperimentPlan plan = PlanExperiment(o.config, e);
  const ExperimentRunSummary s = RunExperiment(plan, e);
  LogInfo("experiment {}: {} cells computed, {} reused", plan.experiment->name, s.computed, s.reused);
  if (no_report) return 0;
  const auto files = report::WriteExperimentReport(plan, s.results, plan.out_dir / "report");
  for (const auto& w : files.warnings) LogWarn("report: {}", w);
  std::fputs(files.markdown.c_str(), stdout);
  for (const auto& p : files.tables) LogInfo("report: wrote {}", p.string());
  for (const auto& p : files.plots) LogInfo("report: wrote {}", p.string());
  return 0;
}

int Run(const RunFileOptions& o, ExperimentRunOptions& e, bool no_report, const std::string& shard) {
  if (IsExperimentFile(o.config)) return RunExperimentFile(o, e, no_report, shard);
  if (!shard.empty()) {
    const Shard s = ParseShard(shard);
    const RunPlan plan = PlanRunFile(o);
    const RunLock run_lock = RunLock::Acquire(plan.out_dir, RunLock::Mode::kShared, "vprbench run " + o.config + " --shard " + shard);
    return ShardDone(s, RunShard(RunFileShardWork(plan), s));
  }
  if (e.stand_in || e.jobs != 1) LogWarn("--stand-in and --jobs apply to experiment files only");
  const RunFileSummary s = RunConfigFile(o);  // takes the output folder's run lock
  std::fputs(s.table.c_str(), stdout);
  return 0;
}

}  // namespace

Command RunCommand() {
  return {"run", "Run a pipeline configuration (and its variants) on a dataset; write JSON results, print Recall@K",
          [](CLI::App& sub) -> std::function<int()> {
            auto o = std::make_shared<RunFileOptions>();
            auto e = std::make_shared<ExperimentRunOptions>();
            auto no_report = std::make_shared<bool>(false);
            auto max_memory = std::make_shared<std::string>();
            sub.footer("\n" + ConfigKeysHelp());  // the struct's defaults, from the field table
            sub.add_option("config", o->config, "Run configuration or experiment YAML (docs/config.md, docs/experiments.md)")->required();
            AddRunFileFlags(sub, *o, *max_memory);
            sub.add_flag("--stand-in", e->stand_in, "Experiments: run on seeded synthetic stand-in worlds");
            sub.add_option("--stand-in-dir", e->stand_in_dir, "Experiments: where stand-in worlds are kept");
            sub.add_option("--jobs", e->jobs, "Experiments: cell groups run side by side (the thread budget is shared)");
            sub.add_flag("--no-report", *no_report, "Experiments: do not write the report");
            auto shard = std::make_shared<std::string>();
            sub.add_option("--shard", *shard,
                           "Do only piece I of N (1 <= I <= N) of the work, e.g. --shard 2/4; pieces share the work "
                           "directory and may run at the same time; a plain run afterwards merges (docs/slurm.md)");
            return [o, e, no_report, shard, max_memory]() -> int {
              try {
                ParseRunFileFlags(*o, *max_memory);
                return Run(*o, *e, *no_report, *shard);
              } catch (const RunLockedError& err) {
                std::fprintf(stderr, "error: %s\n", err.what());
                return kRunLockedExitCode;
              }
            };
          }};
}

}  // namespace vpr::cli
