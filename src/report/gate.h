// The recall regression gate (`vprbench check EXP.yaml --against results/baselines/EXP/`): every metric of
// every cell (recall.K, map.<protocol>) compared with committed baselines, which are result JSON files as
// `vprbench run` writes them minus the per-query arrays (predictions, first_hit). A metric that drops by
// more than the experiment's `tolerance` (a fraction: 0.01 = one point of recall) fails the gate.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "experiment/runner.h"

namespace vpr::report {

struct GateRow {
  std::string cell, dataset, metric;
  std::optional<double> baseline, current;
  std::string status;  // ok | better | DROP | new (no baseline) | MISSING (baseline without result) | config changed
};

struct GateOutcome {
  std::vector<GateRow> rows;
  size_t compared = 0, dropped = 0, missing = 0, added = 0;
  bool failed() const { return dropped > 0 || missing > 0; }
  std::string Table(bool all = false) const;  // Markdown diff table (all rows, or those not ok) + summary
};

GateOutcome CompareWithBaselines(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results,
                                 const fs::path& baseline_dir, double tolerance);
// Writes the baselines: <dir>/<dataset>/<label slug>.json for every result; removes baselines of cells that
// no longer exist.
void UpdateBaselines(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results,
                     const fs::path& baseline_dir);
// A result as stored in a baseline (per-query arrays dropped).
nlohmann::ordered_json BaselineOf(const nlohmann::ordered_json& result);

}  // namespace vpr::report
