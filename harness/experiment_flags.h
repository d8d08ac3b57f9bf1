// Flags shared by the experiment subcommands (plan, run, report, check): where the data is, where results go,
// the stand-in worlds, --set and --only.
#pragma once

#include <CLI/CLI.hpp>

#include "experiment/runner.h"

namespace vpr::cli {

inline void AddExperimentFlags(CLI::App& sub, ExperimentRunOptions& o) {
  sub.add_option("--data-root", o.data_root, "Data root (default: $VPRBENCH_DATA, else the current folder)");
  sub.add_option("--vocab-root", o.vocab_root, "Vocabulary root (default: $VPRBENCH_VOCAB_ROOT or <data root>/cache/vocabulary/dinov2_vitg14/l31_value_c32)");
  sub.add_option("--datasets-dir", o.datasets_dir, "Folder of dataset descriptors (default: the project's datasets/)");
  sub.add_option("--out", o.out, "Results folder (default: results/<experiment>, results/stand-in/<experiment> with --stand-in)");
  sub.add_option("--work-dir", o.work_dir, "Artefact folder (default: <out>/work)");
  sub.add_flag("--stand-in", o.stand_in, "Run on seeded synthetic stand-in worlds (same adapter kind and protocol)");
  sub.add_option("--stand-in-dir", o.stand_in_dir, "Where stand-in worlds are kept (default: $VPRBENCH_STANDIN_DIR, else <out>/stand-in-worlds)");
  sub.add_option("--set", o.overrides, "Override a pipeline key in every cell, e.g. --set regions.order=2 (repeatable)");
  sub.add_option("--only", o.only, "Only the cells with these labels");
  sub.add_option("--threads", o.threads, "Total thread budget (default: the file's `threads`, $VPRBENCH_THREADS or all cores)");
}

}  // namespace vpr::cli
