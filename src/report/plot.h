// Figure 8 style plots (paper section 5.4, supplementary table 8): Recall@K against index storage or
// retrieval time per query, one labelled point per result, as a gnuplot script plus a whitespace data file.
// gnuplot (when on PATH) runs on the script file with stdin closed and a time limit, so a report never hangs
// and never fails for want of gnuplot.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "report/paper.h"
#include "report/results.h"

namespace vpr::report {

struct PlotSpec {
  enum class Axis { kStorage, kTime };
  Axis x = Axis::kStorage;
  int recall_k = 1;              // y = R@K in percent
  std::string labels = "label";  // point labels: a TableSpec::rows-style field
  std::string series;            // optional field: one line per value (default: one series "vprbench")
  bool log_x = false;
  std::string title;
  std::string name;              // file stem; default storage_vs_r<K> / time_vs_r<K>
  int width = 800, height = 600;
  // Optional paper points: entries of `paper` for `paper_dataset` that have R@K and Storage (GiB) or
  // Time (ms) in the same (method, setting) row, one series per method (supplementary table 8).
  const PaperReference* paper = nullptr;
  std::string paper_dataset;
  void Check() const;
  std::string Stem() const;
};

struct PlotPoint {
  double x = 0, y = 0;  // in the plot's units (x_unit, percent)
  std::string label;
};
struct PlotSeries {
  std::string title;
  std::vector<PlotPoint> points;  // ordered by x
};
struct PlotData {
  std::string x_label, y_label, x_unit;
  std::vector<PlotSeries> series;
  std::vector<std::string> warnings;  // e.g. points dropped from a log axis
};

PlotData BuildPlotData(const std::vector<LoadedResult>& results, const PlotSpec& spec);
// Whitespace-separated columns x y "label"; series are gnuplot data blocks (two blank lines, `index i`).
std::string GnuplotData(const PlotData& data);
// A script drawing `data_file` (a name relative to the script's folder) to <stem>.png (pngcairo when the
// gnuplot has it, else png) and <stem>.svg.
std::string GnuplotScript(const PlotData& data, const PlotSpec& spec, const std::string& data_file);

struct PlotOutcome {
  fs::path script, data, png, svg;
  bool ran = false;       // gnuplot ran and both images exist
  std::string message;    // what happened / how to draw the plot by hand
};
// Writes <dir>/<stem>.gp and <dir>/<stem>.dat and, when `run` and gnuplot is on PATH, runs it in `dir`.
PlotOutcome WritePlot(const std::vector<LoadedResult>& results, const PlotSpec& spec, const fs::path& dir,
                      bool run = true);

// The full path of an executable found on PATH.
std::optional<fs::path> FindOnPath(const std::string& program);

struct ProcessResult {
  int exit_code = -1;    // -1 when it did not exit normally
  bool timed_out = false;
  std::string output;    // stdout and stderr, interleaved
};
// Runs argv[0] (searched on PATH) in `workdir` with stdin from /dev/null; kills its process group after
// `timeout_s` seconds.
ProcessResult RunProcess(const std::vector<std::string>& argv, const fs::path& workdir, int timeout_s);

}  // namespace vpr::report
