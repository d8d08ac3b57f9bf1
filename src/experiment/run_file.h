// Run configuration files (docs/config.md): a dataset, a base pipeline configuration and optional labelled
// variants (partial overrides, deep-merged into the base). Each cell writes one JSON result; a cell whose
// result file already holds the same canonical configuration is not recomputed (a killed run resumes).
#pragma once

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "datasets/dataset.h"
#include "experiment/config.h"
#include "experiment/pipeline.h"
#include "util/fs.h"

namespace vpr {

struct RunFileOptions {
  std::string config;                    // the YAML file
  std::string data_root, vocab_root, datasets_dir, out, work_dir;  // empty = defaults (see RunConfigFile)
  int threads = 0;
  std::vector<std::string> overrides;    // "regions.order=2": pipeline keys
  std::vector<std::string> only;         // labels of the variants to run (empty = all)
  bool force = false;
  long long max_memory = 0;              // --max-memory in bytes (0: no limit)
  long long part_bytes = 0;              // --part-bytes: descriptor artefact part size (0: RunOptions' default)
};

struct CellResult {
  std::string label;
  fs::path file;
  nlohmann::ordered_json result;
  bool reused = false;
};

struct RunFileSummary {
  std::string name, dataset;
  fs::path out_dir;
  std::vector<CellResult> cells;
  std::string table;  // Markdown Recall@K table of the cells
};

// A run file expanded: the dataset, the run options shared by its cells, and the cells selected by --only.
struct RunFileCell {
  std::string label;
  PipelineConfig config;
  fs::path file;       // <out>/<slug>.json
  std::string run_id;  // RunIdentity: a stored result with this run_id is current
};
struct RunPlan {
  std::string name;
  fs::path out_dir;
  Dataset dataset;
  DatasetContext ctx;
  RunOptions run_options;  // work_dir, threads, fresh (--force)
  nlohmann::ordered_json dataset_warnings;  // recorded in every cell's result
  std::vector<RunFileCell> cells;
  bool force = false;
};
RunPlan PlanRunFile(const RunFileOptions& options);
// The stored result of `cell` if it is current (same run_id) and --force is not given.
std::optional<nlohmann::ordered_json> CurrentResult(const RunPlan& plan, const RunFileCell& cell);
// Runs the pipeline of one cell and writes its result file atomically.
CellResult ComputeCell(const RunPlan& plan, const RunFileCell& cell);

// Resolution of defaults: data root = --data-root, else the file's `data_root` (relative to the file), else
// $VPRBENCH_DATA, else the file's folder. Vocabulary root = --vocab-root, `vocab_root`, $VPRBENCH_VOCAB_ROOT,
// else <data root>/cache/vocabulary/dinov2_vitg14/l31_value_c32. Output = --out, `output` (relative to the
// current folder), else results/<name>. Work dir = --work-dir, else <output>/work.
// PlanRunFile, then every cell that has no current result is computed (ComputeCell), under the output folder's
// run lock (experiment/locks.h: RunLockedError when another run holds it).
RunFileSummary RunConfigFile(const RunFileOptions& options);

// Deep merge: maps merge key by key, anything else in `over` replaces `base`.
YAML::Node MergeYaml(const YAML::Node& base, const YAML::Node& over);
// "a.b.c=value" -> {a: {b: {c: value}}} (value parsed as YAML).
YAML::Node ParseOverride(const std::string& assignment);
// Markdown table: label | R@K... | DB segments | storage | ms/query.
std::string RecallTable(const std::vector<CellResult>& cells);
std::string Slug(const std::string& label);

}  // namespace vpr
