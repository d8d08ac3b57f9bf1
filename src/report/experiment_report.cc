#include "report/experiment_report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "report/paper.h"
#include "report/plot.h"
#include "report/results.h"
#include "util/error.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr::report {

std::vector<nlohmann::ordered_json> ReadPlanResults(const ExperimentPlan& plan) {
  std::vector<nlohmann::ordered_json> out;
  for (const auto& c : plan.cells) {
    std::error_code ec;
    if (!fs::exists(c.result_file, ec)) continue;
    try {
      out.push_back(nlohmann::ordered_json::parse(ReadFile(c.result_file)));
    } catch (const std::exception& e) {
      ThrowInput("result '{}' is not valid JSON: {}", c.result_file.string(), e.what());
    }
  }
  return out;
}

std::vector<double> RecallCurve(const nlohmann::ordered_json& r, int max_k) {
  std::vector<double> curve(static_cast<size_t>(max_k), 0.0);
  const double denom = r.value("recall_denominator", 0.0);
  if (!r.contains("first_hit") || denom <= 0) return curve;
  for (const auto& h : r.at("first_hit")) {
    const int rank = h.get<int>();
    if (rank < 0) continue;
    for (int k = rank; k < max_k; ++k) curve[static_cast<size_t>(k)] += 1.0;
  }
  for (auto& v : curve) v /= denom;
  return curve;
}

namespace {

std::string ShortKey(const std::string& key) {
  const size_t dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string Header(const std::string& key) {
  if (key == "method") return "Method";
  if (key == "dataset") return "Dataset";
  if (key == "label") return "Configuration";
  return ShortKey(key);
}

std::string AxisValue(const nlohmann::ordered_json& r, const std::string& key) {
  if (key == "method") return r.value("method", "");
  if (key == "dataset") return r.contains("cell") ? r["cell"].value("dataset", "") : "";
  if (key == "label") return r.value("label", "");
  if (r.contains("axes") && r["axes"].contains(key)) return r["axes"][key].get<std::string>();
  return "";
}

struct Point {
  double x = 0, y = 0;
  std::string label;
  double order = 0;  // position along the swept axis
};
struct Series {
  std::string title;
  bool line = false;
  std::vector<Point> points;
};

std::string Gp(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

double Num(const std::string& s, double fallback) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    return used == s.size() ? v : fallback;
  } catch (const std::exception&) {
    return fallback;
  }
}

// Writes <stem>.dat and <stem>.gp into dir and runs gnuplot on it (PNG via pngcairo, and SVG).
void WriteGnuplot(const fs::path& dir, const std::string& stem, const std::string& title, const std::string& xlabel,
                  const std::string& ylabel, bool log_x, std::vector<Series> series, bool run,
                  ExperimentReportFiles* files) {
  std::erase_if(series, [](const Series& s) { return s.points.empty(); });
  if (series.empty()) {
    files->warnings.push_back(fmt::format("plot {}: no points", stem));
    return;
  }
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (auto& s : series) {
    std::erase_if(s.points, [&](const Point& p) { return log_x && p.x <= 0; });
    for (const auto& p : s.points) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
  }
  if (!std::isfinite(x0)) return;
  auto fx = [&](double x) { return log_x ? std::log10(x) : x; };
  // Axes start where the data does: 6 % padding on each side (in the log domain on a log axis).
  double lx0 = fx(x0), lx1 = fx(x1), ly0 = y0, ly1 = y1;
  if (lx1 - lx0 < 1e-9) lx0 -= 0.5, lx1 += 0.5;
  if (ly1 - ly0 < 1e-9) ly0 -= 1, ly1 += 1;
  const double px = 0.06 * (lx1 - lx0), py = 0.08 * (ly1 - ly0);
  lx0 -= px, lx1 += px, ly0 -= py, ly1 += py;
  auto nx = [&](double x) { return (fx(x) - lx0) / (lx1 - lx0); };
  auto ny = [&](double y) { return (y - ly0) / (ly1 - ly0); };

  std::string dat;
  for (size_t i = 0; i < series.size(); ++i) {
    auto& s = series[i];
    std::sort(s.points.begin(), s.points.end(), [&](const Point& a, const Point& b) {
      return s.line ? a.order < b.order : a.x < b.x;
    });
    dat += "# " + s.title + "\n";
    for (const auto& p : s.points) dat += fmt::format("{:.9g} {:.9g}\n", p.x, p.y);
    dat += "\n\n";
  }
  // Label placement: boxes in plot-normalised units (about 7 x 12 px characters on an 800 x 600 plot area),
  // first free position among eight around the point; none free -> the label is left out.
  struct Box {
    double a, b, c, d;
  };
  std::vector<Box> taken;
  for (const auto& s : series)
    for (const auto& p : s.points) taken.push_back({nx(p.x) - 0.01, ny(p.y) - 0.013, nx(p.x) + 0.01, ny(p.y) + 0.013});
  const double cw = 0.0105, ch = 0.027;
  std::string labels;
  size_t dropped = 0;
  for (const auto& s : series)
    for (const auto& p : s.points) {
      if (p.label.empty()) continue;
      const double w = cw * static_cast<double>(p.label.size());
      const double offs[8][2] = {{0.8, 0.7}, {0.8, -0.9}, {-0.8 - p.label.size(), 0.7}, {-0.8 - p.label.size(), -0.9},
                                 {-0.5 * p.label.size(), 1.3}, {-0.5 * p.label.size(), -1.5}, {1.0, 0}, {-1.0 - p.label.size(), 0}};
      bool placed = false;
      for (const auto& o : offs) {
        const Box b{nx(p.x) + o[0] * cw, ny(p.y) + o[1] * ch - 0.5 * ch, nx(p.x) + o[0] * cw + w, ny(p.y) + o[1] * ch + 0.5 * ch};
        if (b.a < 0 || b.c > 1 || b.b < 0 || b.d > 1) continue;
        bool clash = false;
        for (const auto& t : taken)
          if (b.a < t.c && t.a < b.c && b.b < t.d && t.b < b.d) clash = true;
        if (clash) continue;
        taken.push_back(b);
        labels += fmt::format("set label {} at {:.9g},{:.9g} left offset char {:.2f},{:.2f} font \",8\"\n", Gp(p.label),
                              p.x, p.y, o[0], o[1]);
        placed = true;
        break;
      }
      if (!placed) ++dropped;
    }
  if (dropped) files->warnings.push_back(fmt::format("plot {}: {} point label(s) left out (no free place)", stem, dropped));
  std::string gp;
  gp += "# Written by vprbench report: gnuplot " + stem + ".gp\n";
  gp += "set title " + Gp(title) + " noenhanced\nset xlabel " + Gp(xlabel) + " noenhanced\nset ylabel " + Gp(ylabel) + " noenhanced\n";
  gp += "set grid\nset key outside right top noenhanced\n";
  if (log_x) gp += "set logscale x\n";
  gp += fmt::format("set xrange [{:.9g}:{:.9g}]\nset yrange [{:.9g}:{:.9g}]\n", log_x ? std::pow(10, lx0) : lx0,
                    log_x ? std::pow(10, lx1) : lx1, ly0, ly1);
  gp += labels;
  gp += "if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) { set terminal pngcairo noenhanced size 1000,600 } else { set terminal png size 1000,600 }\n";
  gp += "set output " + Gp(stem + ".png") + "\n";
  std::vector<std::string> plots;
  for (size_t i = 0; i < series.size(); ++i)
    plots.push_back(fmt::format("{} index {} using 1:2 with {} lt {} pt 7 ps 1.1 title {}", Gp(stem + ".dat"), i,
                                series[i].line && series[i].points.size() > 1 ? "linespoints" : "points", i + 1,
                                Gp(series[i].title)));
  gp += "plot " + Join(plots, ", \\\n     ") + "\n";
  gp += "set terminal svg noenhanced size 1000,600\nset output " + Gp(stem + ".svg") + "\nreplot\nunset output\n";
  EnsureDir(dir);
  WriteFileAtomic(dir / (stem + ".dat"), dat);
  WriteFileAtomic(dir / (stem + ".gp"), gp);
  if (!run || !FindOnPath("gnuplot")) {
    files->plots.push_back(dir / (stem + ".gp"));
    if (run) files->warnings.push_back(fmt::format("gnuplot is not installed: draw with  cd {} && gnuplot {}.gp", dir.string(), stem));
    return;
  }
  const ProcessResult pr = RunProcess({"gnuplot", stem + ".gp"}, dir, 120);
  if (pr.exit_code != 0) {
    files->warnings.push_back(fmt::format("gnuplot failed on {}: {}", (dir / (stem + ".gp")).string(), pr.output));
    return;
  }
  files->plots.push_back(dir / (stem + ".png"));
  files->plots.push_back(dir / (stem + ".svg"));
}

double RecallAt(const nlohmann::ordered_json& r, int k) {
  const std::string key = std::to_string(k);
  if (r.contains("recall") && r["recall"].contains(key)) return 100.0 * r["recall"][key].get<double>();
  const auto c = RecallCurve(r, k);
  return 100.0 * c.back();
}

}  // namespace

ResultTable ExperimentTable(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results) {
  const Experiment& e = *plan.experiment;
  std::vector<LoadedResult> loaded;
  for (size_t i = 0; i < results.size(); ++i) loaded.push_back({fs::path(), results[i], fmt::format("cell {}", results[i].value("label", ""))});
  TableSpec spec;
  spec.rows = "cell.row";
  spec.row_header = e.report.row_header.empty() ? Header(e.report.rows) : e.report.row_header;
  if (e.report.group != "none" && !e.report.group.empty()) spec.column_group = "cell.group";
  if (!e.report.sections.empty()) spec.sections = "cell.section";
  for (size_t i = 0; i < e.report.columns.size(); ++i) {
    spec.columns.push_back(ColumnSpec::Parse(e.report.columns[i]));
    if (i < e.report.column_metrics.size() && !e.report.column_metrics[i].empty())
      spec.columns.back().metric = e.report.column_metrics[i];
  }
  std::optional<PaperReference> paper;
  if (!plan.paper_file.empty()) {
    paper = LoadPaperReference(plan.paper_file);
    spec.reference.paper = &*paper;
  }
  spec.caption = e.report.caption.empty() ? (paper ? paper->caption : e.description) : e.report.caption;
  if (plan.stand_in) spec.caption = "STAND-IN worlds (synthetic, not a reproduction): " + spec.caption;
  spec.label = "tab:" + e.name;
  ResultTable t = FromResults(loaded, spec);
  return t;
}

ExperimentReportFiles WriteExperimentReport(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results,
                                            const fs::path& dir, bool run_gnuplot) {
  const Experiment& e = *plan.experiment;
  ExperimentReportFiles files;
  if (results.empty()) ThrowInput("experiment {}: no results yet in {} (run it first)", e.name, plan.out_dir.string());
  ResultTable t = ExperimentTable(plan, results);
  files.warnings = t.warnings;
  WriteOptions wo;
  wo.bold_best = e.report.bold_best;
  wo.reference = t.HasReference() ? ReferenceStyle::kInline : ReferenceStyle::kNone;
  std::string md = "## " + e.name + (e.description.empty() ? "" : ": " + e.description) + "\n\n";
  if (plan.stand_in)
    md += "> **Stand-in numbers**: every dataset is a seeded synthetic world with the same adapter kind and protocol; "
          "they test the pipeline and the report, they are not reproductions of the paper.\n\n";
  if (!plan.paper_file.empty()) md += "Paper reference: `" + fs::relative(plan.paper_file, ProjectSourceDir()).string() + "` (paper number and ours - paper in brackets).\n\n";
  md += ToMarkdown(t, wo);
  if (!plan.unavailable.empty()) {
    md += "\nNot available in this build (left out):\n\n";
    for (const auto& u : plan.unavailable) md += "- " + u.label + " [" + u.dataset + "]: " + u.reason + "\n";
  }
  for (const auto& l : e.limitations) md += "\nLimitation: " + l + "\n";
  files.markdown = md;
  EnsureDir(dir);
  for (const char* f : {"md", "tex", "csv"}) {
    const fs::path p = dir / (e.name + "." + f);
    WriteFileAtomic(p, std::string(f) == "md" ? md : Render(t, f, wo));
    files.tables.push_back(p);
  }

  std::optional<PaperReference> paper;
  if (!plan.paper_file.empty()) paper = LoadPaperReference(plan.paper_file);
  const bool many_datasets = e.datasets.size() > 1;
  for (const auto& p : e.report.plots) {
    const std::string tag = plan.stand_in ? " [stand-in]" : "";
    std::map<std::string, Series> by_key;
    std::vector<std::string> order;
    auto series_of = [&](const nlohmann::ordered_json& r, const std::string& swept) -> Series& {
      // Everything but the swept key tells series apart: lines never join unrelated configurations.
      std::vector<std::string> parts;
      if (!r.value("method", "").empty()) parts.push_back(r.value("method", ""));
      if (many_datasets) parts.push_back(AxisValue(r, "dataset"));
      if (r.contains("axes"))
        for (const auto& [k, v] : r["axes"].items())
          if (k != swept && !v.get<std::string>().empty()) parts.push_back(ShortKey(k) + "=" + v.get<std::string>());
      if (swept.empty()) parts = {r.value("label", "") + (many_datasets ? " " + AxisValue(r, "dataset") : "")};  // every cell on its own
      std::string key = Join(parts, " ");
      if (key.empty()) key = r.value("label", "");
      if (!by_key.count(key)) order.push_back(key);
      Series& s = by_key[key];
      s.title = key;
      s.line = !swept.empty();
      return s;
    };
    std::string stem = p.name, xlabel, title = p.title.empty() ? e.name : p.title;
    bool log_x = false;
    if (p.kind == "storage" || p.kind == "time") {
      log_x = true;
      const bool storage = p.kind == "storage";
      if (stem.empty()) stem = fmt::format("{}_vs_r{}", storage ? "storage" : "time", p.recall_k);
      double max_bytes = 0;
      for (const auto& r : results) max_bytes = std::max(max_bytes, r.value("storage_bytes", 0.0));
      const char* unit = max_bytes >= 1ull << 30 ? "GiB" : max_bytes >= 1 << 20 ? "MiB" : "KiB";
      const double scale = max_bytes >= 1ull << 30 ? 1.0 / (1ull << 30) : max_bytes >= 1 << 20 ? 1.0 / (1 << 20) : 1.0 / 1024;
      xlabel = storage ? fmt::format("index storage ({}, log scale)", unit) : "retrieval time per query (ms, log scale)";
      for (size_t i = 0; i < results.size(); ++i) {
        const auto& r = results[i];
        Series& s = series_of(r, p.along);
        const std::string lv = AxisValue(r, p.point_label);
        s.points.push_back({storage ? r.value("storage_bytes", 0.0) * scale : r.value("retrieval_ms_per_query", 0.0),
                            RecallAt(r, p.recall_k), lv.empty() ? "" : ShortKey(p.point_label) + "=" + lv,
                            Num(AxisValue(r, p.along), static_cast<double>(i))});
      }
      if (paper && !p.paper_points.empty()) {
        // The paper's (method, setting) rows with R@K and Storage/Time on that dataset: one series per method.
        std::map<std::string, Series> ps;
        for (const auto& en : paper->entries) {
          if (NormalizeKey(en.dataset) != NormalizeKey(p.paper_points) || en.metric != fmt::format("R@{}", p.recall_k) || !en.value)
            continue;
          const PaperEntry* x = paper->Find(en.method, en.dataset, storage ? "Storage" : "Time", en.setting);
          if (!x || !x->value) continue;
          const double xv = storage ? *x->value * (1ull << 30) * scale : *x->value;
          Series& s = ps["paper: " + en.method];
          s.title = "paper: " + en.method;
          s.line = true;
          const std::string setting = en.setting;
          s.points.push_back({xv, *en.value, setting, Num(setting.substr(setting.find('=') + 1), static_cast<double>(s.points.size()))});
        }
        for (auto& [k, s] : ps) {
          order.push_back(k);
          by_key[k] = s;
        }
      }
    } else if (p.kind == "axis") {
      if (stem.empty()) stem = fmt::format("r{}_vs_{}", p.recall_k, ShortKey(p.x));
      xlabel = Header(p.x);
      for (const auto& r : results) {
        const std::string v = AxisValue(r, p.x);
        const double xv = Num(v, NAN);
        if (std::isnan(xv)) continue;
        Series& s = series_of(r, p.x);
        s.points.push_back({xv, RecallAt(r, p.recall_k), "", xv});
      }
    } else {  // recall_at_k
      if (stem.empty()) stem = "recall_at_k";
      xlabel = "K";
      for (const auto& r : results) {
        Series& s = series_of(r, "K");
        s.title = r.value("label", "") + (many_datasets ? " " + AxisValue(r, "dataset") : "");
        const auto curve = RecallCurve(r, p.max_k);
        for (int k = 1; k <= p.max_k; ++k) s.points.push_back({static_cast<double>(k), 100.0 * curve[k - 1], "", static_cast<double>(k)});
      }
    }
    std::vector<Series> ordered;
    for (const auto& k : order) ordered.push_back(by_key[k]);
    WriteGnuplot(dir, stem, title + tag, xlabel, p.kind == "recall_at_k" ? "Recall@K (%)" : fmt::format("R@{} (%)", p.recall_k),
                 log_x, ordered, run_gnuplot, &files);
  }
  return files;
}

}  // namespace vpr::report
