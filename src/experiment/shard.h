// Sharded runs: `vprbench run CONFIG --shard I/N` does the I-th of N pieces of a run file's work, so that any
// scheduler (a Slurm job array, docs/slurm.md) can spread it over machines. The work is a set of units, each
// producing artefacts in the shared work directory:
//   - the PCA fit of each PCA key (SPEC 1.4), one unit;
//   - the descriptors of each descriptor key, N units: image range r of the database and of the queries
//     (ShardRange: whole images at descriptor-group boundaries, written as descriptor parts);
//   - each cell (search, ranking, evaluation, result JSON), one unit.
// Piece I owns PCA units and cells round robin and descriptor range I-1 of every key. Pieces coordinate only
// through the work directory: artefacts are written atomically, and a unit is computed under an exclusive lock
// of its artefact (experiment/locks.h). A piece whose unit is locked takes other work and comes back later;
// a piece that needs an artefact nobody is computing (its owner has not started, or died) computes it itself,
// so every piece finishes with its own units done whatever the others do. A unit whose artefact exists is
// skipped: re-running a piece redoes only what is missing, and the normal `vprbench run` on the finished work
// directory (the merge) finds every result current and computes nothing.
#pragma once

#include <functional>
#include <string>

#include "experiment/run_file.h"
#include "experiment/runner.h"

namespace vpr {

struct Shard {
  int index = 1;  // 1-based: piece I of N
  int count = 1;
};
// "I/N" with 1 <= I <= N.
Shard ParseShard(const std::string& spec);

struct ShardReport {
  int units = 0;             // units of the whole run that were not done when the piece started
  int computed = 0;          // units this piece computed (its own and others' it needed)
  int done_by_others = 0;    // own units another piece finished first
  double waited_seconds = 0; // time spent waiting for units locked by other pieces
};

// The cells a sharded run may compute, whatever file format listed them (run files here; experiment files
// through the experiment runner).
struct ShardCell {
  std::string label;
  const Dataset* dataset = nullptr;
  PipelineConfig config;
  std::string lock_name;           // unique per cell: names its lock file
  std::function<bool()> current;   // whether its result exists and is current
  std::function<void()> compute;   // computes it and writes its result
};
struct ShardWork {
  DatasetContext ctx;
  RunOptions run_options;          // work_dir (shared by the pieces), threads
  std::vector<ShardCell> cells;
};

ShardReport RunShard(const ShardWork& work, Shard shard);
// The cells of a run file (PlanRunFile); --force is refused (pieces would delete each other's artefacts).
ShardWork RunFileShardWork(const RunPlan& plan);
// The cells of an experiment file (PlanExperiment); a cell is computed by RunExperiment on that cell alone.
// Cells whose dataset is missing are an error, as for RunExperiment.
ShardWork ExperimentShardWork(const ExperimentPlan& plan, const ExperimentRunOptions& options);

}  // namespace vpr
