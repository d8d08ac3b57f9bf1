// One self-contained HTML page per report (`vprbench report ... --html`, docs/pictures.md): the tables, the
// plots (PNG) and a gallery of qualitative pictures, every image embedded as a data: URI, no script and no
// external resource, so the page opens from disk without a server. Stand-in results are marked as such.
#pragma once

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include <string>
#include <string_view>
#include <vector>

#include "experiment/runner.h"
#include "report/experiment_report.h"
#include "report/table.h"
#include "viz/show.h"

namespace vpr::viz {

std::string Base64(std::string_view bytes);
std::string DataUri(std::string_view bytes, std::string_view mime);

struct GalleryItem {
  std::string caption;
  cv::Mat picture;
  fs::path file;  // where it was also written (empty: only embedded)
};

struct HtmlReport {
  std::string title;
  std::vector<std::string> subtitle;   // lines under the title
  bool stand_in = false;               // a banner: synthetic stand-in results, not reproductions
  std::vector<report::ResultTable> tables;
  std::vector<fs::path> plots;         // PNG files (others are skipped)
  std::vector<GalleryItem> gallery;
  std::vector<std::string> notes;      // e.g. why the gallery is short
};

std::string RenderHtml(const HtmlReport& report);
void WriteHtml(const fs::path& path, const HtmlReport& report);

// The gallery of a set of results: the best queries, the worst queries and the disagreements of the best
// segment row against the baseline row. The baseline row is the first result whose regions are global or
// precomputed (else the first result); the best segment row the other result with the highest R@1 whose
// pictures can show segments (else the highest R@1). Pictures are recomputed (viz/retrieval.h) and, when
// `pictures_dir` is set, also written there.
struct GalleryOptions {
  int best = 2, worst = 2, disagree = 2;
  ShowOptions show;
  RecomputeOptions recompute;
  fs::path pictures_dir;
};
std::vector<GalleryItem> ResultsGallery(const std::vector<fs::path>& result_files, const GalleryOptions& options,
                                        std::vector<std::string>* notes);

// Whether any of the results is a stand-in result ("stand_in": true).
bool AnyStandIn(const std::vector<nlohmann::ordered_json>& results);

// `vprbench report EXP.yaml --html`: <dir>/<experiment>.html with the experiment's table, the PNG plots of
// `files` and the gallery of its cells' results (pictures also under <dir>/gallery). Returns the page's path.
fs::path WriteExperimentHtml(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results,
                             const report::ExperimentReportFiles& files, const fs::path& dir,
                             const RecomputeOptions& recompute);

}  // namespace vpr::viz
