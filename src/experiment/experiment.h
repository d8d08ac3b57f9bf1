// Experiment files (docs/experiments.md): datasets x named method rows x sweep axes (cartesian product and
// zipped groups, include/exclude rules, per-dataset overrides), expanded into cells. A cell is a pipeline
// configuration as a YAML node (base, dataset overrides, method, axis values merged in that order) parsed by
// PipelineConfig::FromYaml, so any configuration key can be an axis without this file knowing the keys.
// Every error names the file and line, and unknown keys get a "did you mean" suggestion.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "experiment/config.h"
#include "util/fs.h"

namespace vpr {

struct ExperimentDataset {
  std::string name;        // descriptor name (datasets/NAME.yaml), the result folder
  YAML::Node descriptor;   // what LoadDataset receives: the name, or {extends: name, ...overrides}
  std::string paper;       // the dataset's name in results/paper/ (default: the name)
  std::string label;       // column header (default: paper)
  YAML::Node pipeline;     // per-dataset pipeline overrides
  int line = 0;
};

struct ExperimentMethod {
  std::string name;        // row label, e.g. "SegVLAD-PreT (D)"
  std::string paper;       // the method's name in results/paper/ (default: name)
  YAML::Node pipeline;     // pipeline keys of this method
  std::string label;       // label template of this method's cells (default: the experiment's)
  std::string setting;     // paper setting template of this method's cells (default: report.setting)
  int line = 0;
};

// One axis: a single key (sweep) or several keys advancing together (a zipped group). values[i][k] is the
// value of keys[k] at step i; a null value leaves the key unset.
struct ExperimentAxis {
  std::vector<std::string> keys;
  std::vector<std::vector<YAML::Node>> values;
  int line = 0;
};

// include: an extra cell (for the named method/dataset, or every one) with these key values; exclude: drops
// every cell whose method, dataset and axis values match all the entry's keys.
struct ExperimentRule {
  std::string method, dataset, label;        // empty = any
  std::vector<std::pair<std::string, YAML::Node>> keys;  // dotted keys -> value
  int line = 0;
};

struct ExperimentPlot {
  // storage | time: R@K vs index storage / retrieval ms per query (log x, paper figure 8);
  // axis: R@K vs the numeric value of `x` (an axis key; e.g. regions.order, dataset.ground_truth.window);
  // recall_at_k: Recall@K curves for K = 1..max_k, one per cell.
  std::string kind;
  std::string x;           // axis plots: the axis key
  std::string along;       // storage/time: the swept key that lines follow (empty: points only)
  std::string point_label; // key whose value labels each point (default: along)
  int recall_k = 1;
  int max_k = 25;
  std::string name, title;
  std::string paper_points;  // storage/time: add the paper's points of this paper dataset
  int line = 0;
};

struct ExperimentReport {
  std::string rows = "method";    // method | dataset | label | an axis key
  std::string group = "dataset";  // dataset | method | an axis key | none
  std::string sections;           // optional: method | dataset | an axis key
  std::vector<std::string> columns = {"R@1", "R@5"};  // report ColumnSpec strings (docs/report.md)
  std::vector<std::string> column_metrics;           // paper metric per column ("" = the source's default)
  std::string row_header;
  std::string setting;            // paper setting template, e.g. "order={regions.order}" (empty: none)
  std::string caption;
  bool bold_best = true;
  std::vector<ExperimentPlot> plots;
};

struct Experiment {
  fs::path file;
  std::string name, description;
  fs::path paper;                 // results/paper/NAME.yaml (relative to the project), empty if none
  std::vector<ExperimentDataset> datasets;
  YAML::Node base;                // pipeline keys of every cell
  std::vector<ExperimentMethod> methods;  // empty: one unnamed method
  std::vector<ExperimentAxis> axes;       // cartesian product of these (zipped groups are one axis each)
  std::vector<ExperimentRule> include, exclude;
  std::string label_template;     // e.g. "{method} o{regions.order}"; default: method and axis values
  double tolerance = 0.01;        // regression gate: largest allowed drop of a metric (fraction, 0.01 = 1 point)
  int threads = 0;
  YAML::Node stand_in_world;      // stand-in world options (synth keys: preset, seed, db, queries, ...)
  YAML::Node stand_in_pipeline;   // pipeline keys merged into every cell under --stand-in
  std::vector<std::string> limitations;  // free text: what the experiment cannot run yet
  ExperimentReport report;
};

struct ExperimentCell {
  std::string label;
  std::string method, method_paper;
  const ExperimentDataset* dataset = nullptr;
  std::vector<std::pair<std::string, std::string>> axes;  // axis key -> value as text, in axis order
  YAML::Node pipeline;          // the merged pipeline keys
  YAML::Node descriptor;        // the dataset node with `dataset.*` axis values merged
  PipelineConfig config;
  std::string canonical;        // config.CanonicalString()
  std::string descriptor_key;   // config.DescriptorKey(): cells sharing it share descriptors
  fs::path result;              // relative to the output folder: <dataset>/<slug of label>.json
  std::string row, group, section, series, paper_setting;  // report keys
  std::string Value(const std::string& key) const;          // "method", "dataset", "label" or an axis key
};

// Parses and validates an experiment file (no data is read). Throws ConfigError "FILE:LINE: ...".
Experiment LoadExperiment(const fs::path& file);
// Whether a YAML document is an experiment (has `datasets` or `methods`/`sweep`/`zip`) rather than a run file.
bool IsExperimentDocument(const YAML::Node& doc);
bool IsExperimentFile(const fs::path& file);

// The cells of an experiment, datasets outermost, then methods, then axes (first axis slowest), then the
// include rules' cells; exclude rules applied. `overrides` ("regions.order=2") are merged last into every
// cell. Invalid configurations throw ConfigError naming the file, the line and the cell.
// `extra` (e.g. the stand-in pipeline keys) is merged into every cell before the overrides.
// With `unavailable`, cells whose configuration this build cannot run yet ("... is not implemented in this
// build") are listed there (label, reason) instead of failing the expansion.
struct UnavailableCell {
  std::string label, dataset, reason;
};
std::vector<ExperimentCell> ExpandExperiment(const Experiment& exp, const std::vector<std::string>& overrides = {},
                                             const YAML::Node& extra = YAML::Node(),
                                             std::vector<UnavailableCell>* unavailable = nullptr);

// The closest candidate by edit distance, or "" when nothing is close; "did you mean 'x'?" helpers.
std::string ClosestMatch(const std::string& word, const std::vector<std::string>& candidates);
std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates);
// The pipeline keys a default configuration has, as dotted paths ("regions.order", ...).
std::vector<std::string> KnownPipelineKeys();

}  // namespace vpr
