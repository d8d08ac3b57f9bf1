// Flags shared by the experiment subcommands (plan, run, report, check): where the data is, where results go,
// the stand-in worlds, --set and --only; and the flags of a run that `submit` hands on to its pieces.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "experiment/run_file.h"
#include "experiment/runner.h"
#include "util/strings.h"

namespace vpr::cli {

// Where the data, vocabulary, descriptors, results and artefacts are, --set, --only and --threads: the same
// fields in run file options (RunFileOptions) and experiment options (ExperimentRunOptions).
template <class Options>
void AddDataFlags(CLI::App& sub, Options& o) {
  sub.add_option("--data-root", o.data_root, "Data root (default: $VPRBENCH_DATA, else a run file's folder or the current folder)");
  sub.add_option("--vocab-root", o.vocab_root, "Vocabulary root (default: $VPRBENCH_VOCAB_ROOT or <data root>/cache/vocabulary/dinov2_vitg14/l31_value_c32)");
  sub.add_option("--datasets-dir", o.datasets_dir, "Folder of dataset descriptors (default: the project's datasets/)");
  sub.add_option("--out", o.out, "Results folder (default: a run file's 'output', else results/<name>; results/stand-in/<experiment> with --stand-in)");
  sub.add_option("--work-dir", o.work_dir, "Artefact folder for resuming (default: <out>/work)");
  sub.add_option("--set", o.overrides, "Override a pipeline key in every cell, e.g. --set regions.order=2 (repeatable)");
  sub.add_option("--only", o.only, "Only the cells (variants) with these labels");
  sub.add_option("--threads", o.threads, "Total thread budget (default: the file's `threads`, $VPRBENCH_THREADS or all cores)");
}

inline void AddExperimentFlags(CLI::App& sub, ExperimentRunOptions& o) {
  AddDataFlags(sub, o);
  sub.add_flag("--stand-in", o.stand_in, "Run on seeded synthetic stand-in worlds (same adapter kind and protocol)");
  sub.add_option("--stand-in-dir", o.stand_in_dir, "Where stand-in worlds are kept (default: $VPRBENCH_STANDIN_DIR, else <out>/stand-in-worlds)");
}

// The flags of `vprbench run` that every piece of a sharded run repeats (run, submit); `max_memory` keeps
// --max-memory as given, ParseRunFileFlags turns it into bytes once the command line is read.
inline void AddRunFileFlags(CLI::App& sub, RunFileOptions& o, std::string& max_memory) {
  AddDataFlags(sub, o);
  sub.add_flag("--force", o.force, "Recompute cells whose result already exists");
  sub.add_option("--max-memory", max_memory,
                 "Refuse to start a cell whose estimated peak memory exceeds this, e.g. 8G, 512M "
                 "(K/M/G/T = KiB/MiB/GiB/TiB; default: no limit); the message lists the estimate's parts");
  sub.add_option("--part-bytes", o.part_bytes, "Run files: size of the descriptor artefact parts (default 256 MiB)");
}

inline void ParseRunFileFlags(RunFileOptions& o, const std::string& max_memory) {
  if (!max_memory.empty()) o.max_memory = ParseMemorySize(max_memory, "--max-memory");
}

}  // namespace vpr::cli
