// The experiment runner (`vprbench plan` / `vprbench run EXP.yaml`): expands an experiment into cells, loads
// each dataset once (real, or its stand-in world), finds which results and artefacts exist, and runs the
// remaining cells. Cells whose descriptors (or fitted PCA) live in the same artefact folder form a group and
// run one after another, so a sweep over IoU psi or ranking options computes the descriptors once; groups
// run side by side with --jobs N (one forked worker per group, the thread budget split between them). Every
// write is atomic (results, descriptor parts, PCA, matches), so a run killed at any point resumes with the
// same command and gives the same results apart from timing fields.
//
// For sharding (e.g. slurm array jobs): PlanExperiment lists every cell with its result file and artefact
// group; RunExperiment takes the indices of the cells to run.
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "datasets/dataset.h"
#include "experiment/experiment.h"
#include "experiment/pipeline.h"

namespace vpr {

struct ExperimentRunOptions {
  std::string data_root, vocab_root, datasets_dir;  // empty = defaults (docs/experiments.md)
  std::string out;        // default results/<experiment> (results/stand-in/<experiment> with --stand-in)
  std::string work_dir;   // default <out>/work
  int threads = 0;        // total thread budget (0 = the file's `threads`, else $VPRBENCH_THREADS / all cores)
  int jobs = 1;           // groups run side by side
  bool force = false;     // recompute results and artefacts
  bool stand_in = false;  // synthetic stand-in worlds instead of the real datasets
  std::string stand_in_dir;  // default $VPRBENCH_STANDIN_DIR, else <out>/stand-in-worlds
  std::vector<std::string> overrides;  // --set KEY=VALUE, merged into every cell
  std::vector<std::string> only;       // cell labels to keep (empty = all)
  long long max_memory = 0;            // --max-memory in bytes (0: no limit), checked for every cell before any starts
};

struct PlannedCell {
  ExperimentCell cell;
  fs::path result_file;       // absolute
  std::string dataset_key;    // key of ExperimentPlan::datasets ("" when the dataset is missing)
  std::string run_id;         // RunIdentity (empty when the dataset is missing)
  bool done = false;          // its result exists with this run_id: nothing to compute
  std::string descriptors = "-";  // artefact state: cached | partial | none
  std::string pca = "-";          // cached | none | file | off
  CellArtefacts dirs;
  int group = -1;             // artefact-sharing group (cells of one group run in order)
  int64_t images = 0;         // database + query images
};

struct ExperimentPlan {
  std::shared_ptr<const Experiment> experiment;
  std::vector<PlannedCell> cells;
  std::vector<UnavailableCell> unavailable;  // cells this build cannot run yet (not in `cells`)
  fs::path out_dir, work_dir;
  DatasetContext ctx;
  bool stand_in = false;
  std::string paper_table;   // `id` of the experiment's results/paper/ file ("" if none)
  fs::path paper_file;       // resolved path of that file
  std::map<std::string, Dataset> datasets;                  // loaded datasets by key
  std::map<std::string, std::vector<std::string>> missing;  // dataset name -> what is missing
  int threads = 0;           // resolved total budget

  size_t todo() const;
  // The plan as a Markdown table (label, dataset, state, descriptor artefacts, canonical string) followed by
  // the missing files per dataset.
  std::string Describe() const;
};

ExperimentPlan PlanExperiment(const fs::path& file, const ExperimentRunOptions& options);
// The results folder PlanExperiment will use (for the run lock, taken before planning writes anything).
fs::path ExperimentOutDir(const fs::path& file, const ExperimentRunOptions& options);

struct ExperimentRunSummary {
  std::vector<nlohmann::ordered_json> results;  // in cell order (of the cells asked for)
  size_t computed = 0, reused = 0;
};

// Runs the cells `subset` (indices into plan.cells; empty = all). Throws InputError listing the missing files
// per dataset when a cell to run has no data.
ExperimentRunSummary RunExperiment(const ExperimentPlan& plan, const ExperimentRunOptions& options,
                                   const std::vector<size_t>& subset = {});

// The project folder (for results/paper/ and experiments/), from the build.
fs::path ProjectSourceDir();

}  // namespace vpr
