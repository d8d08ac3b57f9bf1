// `vprbench submit CONFIG.yaml --slurm [--array-size N] [--partition P] [--time T] [--cpus C] [--mem M]
//  [--dry-run] [run flags]`: the run file as a Slurm job array of `run --shard I/N` pieces and a dependent merge job
// (docs/slurm.md).
#include <cstdio>

#include "commands.h"
#include "experiment_flags.h"
#include "slurm/submit.h"
#include "util/error.h"
#include "util/log.h"

namespace vpr::cli {

Command SubmitCommand() {
  return {"submit", "Submit a run file to Slurm: a job array of --shard pieces and a merge job that writes the results and the report",
          [](CLI::App& sub) -> std::function<int()> {
            auto o = std::make_shared<RunFileOptions>();
            auto s = std::make_shared<slurm::SlurmOptions>();
            auto use_slurm = std::make_shared<bool>(false);
            auto dry_run = std::make_shared<bool>(false);
            auto max_memory = std::make_shared<std::string>();
            sub.add_option("config", o->config, "Run configuration YAML (see docs/config.md)")->required();
            sub.add_flag("--slurm", *use_slurm, "Submit to Slurm with sbatch (the only scheduler so far)");
            sub.add_option("--array-size", s->array_size, "Pieces (array tasks); default: one per cell still to compute");
            sub.add_option("--partition", s->partition, "sbatch --partition");
            sub.add_option("--time", s->time, "sbatch --time, per piece and for the merge (e.g. 4:00:00)");
            sub.add_option("--cpus", s->cpus, "sbatch --cpus-per-task; also each piece's --threads");
            sub.add_option("--mem", s->mem, "sbatch --mem, per piece and for the merge (e.g. 32G)");
            sub.add_option("--job-name", s->job_name, "sbatch --job-name (default: vprbench-<run name>; the merge adds -merge)");
            sub.add_option("--sbatch-arg", s->sbatch_args, "Another sbatch flag for both scripts, e.g. --sbatch-arg=--account=lab (repeatable)");
            sub.add_option("--program", s->program, "The vprbench executable the jobs run (default: this one; it must be visible on the nodes)");
            sub.add_flag("--dry-run", *dry_run, "Print the scripts and the sbatch commands; write and submit nothing");
            AddRunFileFlags(sub, *o, *max_memory);  // the run's flags, handed on to every piece and the merge
            sub.get_option("--out")->description("As for run; the scripts, logs and status go to <out>/slurm/");
            sub.get_option("--work-dir")->description("As for run (must be on a file system that every node sees)");
            sub.get_option("--threads")->description("Threads per piece (default: the CPUs Slurm gives each task)");
            sub.get_option("--force")->description("Refused: pieces share the results (remove them and work/ instead)");
            sub.add_flag("--stand-in", s->stand_in, "Experiments: run on the stand-in worlds (as for run)");
            sub.add_option("--stand-in-dir", s->stand_in_dir, "Experiments: where the stand-in worlds are kept (as for run)");
            return [o, s, use_slurm, dry_run, max_memory] {
              if (!*use_slurm) ThrowConfig("submit: say which scheduler: --slurm (the only one so far)");
              ParseRunFileFlags(*o, *max_memory);
              const slurm::Submission sub = slurm::Prepare(*o, *s);
              if (sub.pieces == 0)
                LogInfo("submit: all {} cells of '{}' have current results: only the merge job is needed", sub.cells,
                        sub.name);
              else
                LogInfo("submit: {} of {} cells of '{}' to compute, in {} pieces", sub.cells - sub.cells_current,
                        sub.cells, sub.name, sub.pieces);
              if (*dry_run) {
                if (sub.pieces > 0) std::printf("# %s\n%s\n", sub.shard_path().c_str(), sub.shard_script.c_str());
                std::printf("# %s\n%s\n", sub.merge_path().c_str(), sub.merge_script.c_str());
                if (sub.pieces > 0) std::printf("%s\n", sub.ShardCommand(*s).c_str());
                std::printf("%s\n", sub.MergeCommand(*s, sub.pieces > 0 ? "ARRAY_JOB_ID" : "").c_str());
                return 0;
              }
              const slurm::JobIds ids = slurm::Submit(sub, *s);
              if (!ids.array.empty())
                std::printf("array job %s: %d pieces (vprbench run --shard I/%d), logs in %s/logs\n", ids.array.c_str(),
                            sub.pieces, sub.pieces, sub.dir.c_str());
              std::printf("merge job %s: results in %s, report in %s/report\n", ids.merge.c_str(), sub.out_dir.c_str(),
                          sub.out_dir.c_str());
              return 0;
            };
          }};
}

}  // namespace vpr::cli
