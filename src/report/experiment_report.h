// Reports of experiments (`vprbench report EXP.yaml`), laid out like the paper's table: rows, column groups
// and sections from the experiment's `report` section, the paper's number beside ours with the difference
// (results/paper/), the best value per column in bold; Markdown, LaTeX (booktabs) and CSV. Plots with
// gnuplot (PNG and SVG): recall vs storage / retrieval time (log x, paper figure 8), recall vs an axis
// (order, localisation radius), Recall@K curves. Lines join only cells that differ in the swept key alone;
// point labels are placed so that they do not overlap (a label that fits nowhere is left out).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "experiment/runner.h"
#include "report/table.h"

namespace vpr::report {

struct ExperimentReportFiles {
  std::string markdown;            // the table as printed to stdout
  std::vector<fs::path> tables;    // <dir>/<name>.md, .tex, .csv
  std::vector<fs::path> plots;     // .png / .svg written (or .gp scripts when gnuplot is missing)
  std::vector<std::string> warnings;
};

// The table of an experiment's results (in plan cell order).
ResultTable ExperimentTable(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results);
// Writes tables and plots into dir; stand-in results are marked in the caption and the Markdown.
ExperimentReportFiles WriteExperimentReport(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results,
                                            const fs::path& dir, bool run_gnuplot = true);

// Reads the results of every cell of the plan that has one (cells without a result are skipped).
std::vector<nlohmann::ordered_json> ReadPlanResults(const ExperimentPlan& plan);

// Recall@K for K = 1..max_k from a result's first_hit ranks and recall denominator.
std::vector<double> RecallCurve(const nlohmann::ordered_json& result, int max_k);

}  // namespace vpr::report
