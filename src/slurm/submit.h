// `vprbench submit EXP.yaml --slurm`: a run file as a Slurm job array of `vprbench run --shard I/N` pieces plus
// a merge job that depends on the whole array (afterany), checks that every piece finished, then runs the normal
// `vprbench run` (which finds every result current) and `vprbench report`. docs/slurm.md maps the options to
// sbatch flags.
#pragma once

#include <string>
#include <vector>

#include "experiment/run_file.h"

namespace vpr::slurm {

struct SlurmOptions {
  int array_size = 0;                    // pieces; 0: one per cell still to compute
  std::string partition, time, mem, job_name;
  int cpus = 0;                          // --cpus-per-task (0: Slurm's default, 1); also the pieces' --threads
  std::vector<std::string> sbatch_args;  // more sbatch flags as they are, e.g. --account=lab
  std::string program;                   // the vprbench executable the jobs run (default: this one)
  std::string sbatch = "sbatch";
  // Experiment files (docs/experiments.md) only: passed on to every job.
  bool stand_in = false;
  std::string stand_in_dir;
};

struct Submission {
  fs::path dir;                 // <out>/slurm: the scripts, logs/ and status/
  fs::path out_dir;
  std::string name;
  int cells = 0, cells_current = 0;
  int pieces = 0;               // array tasks (0 when every cell is current: only the merge runs)
  std::string shard_script, merge_script;
  fs::path shard_path() const { return dir / "shard.sbatch"; }
  fs::path merge_path() const { return dir / "merge.sbatch"; }
  // The sbatch command lines; `array_job` replaces the array's job id in the merge's.
  std::string ShardCommand(const SlurmOptions& o) const;
  std::string MergeCommand(const SlurmOptions& o, const std::string& array_job) const;
};

// Expands the run file (errors in it are reported now, not in the jobs) and writes the scripts' text; no files.
Submission Prepare(const RunFileOptions& run, const SlurmOptions& slurm);

struct JobIds {
  std::string array, merge;     // array empty when no piece was needed
};
// Writes the scripts, clears the status of an earlier submission and calls sbatch.
JobIds Submit(const Submission& s, const SlurmOptions& slurm);

// A word for /bin/sh: single-quoted unless it is made of safe characters only.
std::string ShellQuote(const std::string& word);

}  // namespace vpr::slurm
