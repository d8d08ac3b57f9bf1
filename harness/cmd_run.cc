// `vprbench run CONFIG.yaml`: one dataset, a base pipeline configuration and optional labelled variants;
// one JSON result per cell, a Recall@K table at the end. Finished cells are not recomputed.
#include <cstdio>
#include <map>

#include "commands.h"
#include "experiment/config.h"
#include "experiment/run_file.h"
#include "util/log.h"

namespace vpr::cli {

Command RunCommand() {
  return {"run", "Run a pipeline configuration (and its variants) on a dataset; write JSON results, print Recall@K",
          [](CLI::App& sub) -> std::function<int()> {
            auto o = std::make_shared<RunFileOptions>();
            sub.footer("\n" + ConfigKeysHelp());  // the struct's defaults, from the field table
            sub.add_option("config", o->config, "Run configuration YAML (see docs/config.md)")->required();
            sub.add_option("--data-root", o->data_root, "Data root (default: $VPRBENCH_DATA, else the config's folder)");
            sub.add_option("--vocab-root", o->vocab_root, "Vocabulary root (default: $VPRBENCH_VOCAB_ROOT or <data root>/cache/vocabulary/dinov2_vitg14/l31_value_c32)");
            sub.add_option("--datasets-dir", o->datasets_dir, "Folder of dataset descriptors (default: the project's datasets/)");
            sub.add_option("--out", o->out, "Folder for the JSON results (default: the config's 'output', else results/<name>)");
            sub.add_option("--work-dir", o->work_dir, "Artefact folder for resuming (default: <out>/work)");
            sub.add_option("--threads", o->threads, "Worker threads (default: $VPRBENCH_THREADS or all cores)");
            sub.add_option("--set", o->overrides, "Override a pipeline key, e.g. --set regions.order=2 (repeatable)");
            sub.add_option("--only", o->only, "Run only the variants with these labels");
            sub.add_flag("--force", o->force, "Recompute cells whose result already exists");
            return [o] {
              const RunFileSummary s = RunConfigFile(*o);
              std::fputs(s.table.c_str(), stdout);
              return 0;
            };
          }};
}

}  // namespace vpr::cli
