// `vprbench report RESULT_OR_DIR... [--format md|tex|csv] [--rows FIELD] [--columns LIST] [--out DIR]
//  [--plot storage|time|both] [--reference results/paper/NAME.yaml]`: Recall@K tables from run results
// (docs/report.md), the paper's number beside ours, and Figure 8 style storage/time plots.
#include <fmt/format.h>

#include <memory>
#include <optional>

#include "commands.h"
#include "experiment/experiment.h"
#include "experiment_flags.h"
#include "report/experiment_report.h"
#include "report/paper.h"
#include "report/plot.h"
#include "report/results.h"
#include "report/table.h"
#include "util/error.h"
#include "util/log.h"
#include "util/strings.h"
#include "viz/html.h"

namespace vpr::cli {

namespace {

struct ReportFlags {
  std::vector<std::string> inputs;
  std::string format = "md", rows = "label", row_header, columns, group, sections, out, name = "table";
  std::string plot, reference, ref_style = "inline", ref_method, ref_dataset, ref_setting, paper_points;
  std::string series, caption, label;
  std::vector<std::string> aliases;
  int recall_k = 1;
  bool sort = false, log_x = false, no_delta = false, bold_best = false, lf = false, no_gnuplot = false, html = false;
};

report::ReferenceStyle ParseStyle(const std::string& s) {
  if (s == "inline") return report::ReferenceStyle::kInline;
  if (s == "columns") return report::ReferenceStyle::kColumns;
  if (s == "none") return report::ReferenceStyle::kNone;
  ThrowConfig("report --ref-style '{}' is not one of inline, columns, none", s);
}

// `vprbench report EXP.yaml`: the experiment's results laid out like the paper (docs/experiments.md).
int RunExperimentReport(const ReportFlags& f, const ExperimentRunOptions& eo) {
  const ExperimentPlan plan = PlanExperiment(f.inputs[0], eo);
  const auto results = report::ReadPlanResults(plan);
  const fs::path dir = f.out.empty() ? plan.out_dir / "report" : fs::path(f.out);
  const auto files = report::WriteExperimentReport(plan, results, dir, !f.no_gnuplot);
  for (const auto& w : files.warnings) LogWarn("report: {}", w);
  if (f.format == "md") fmt::print("{}", files.markdown);
  else fmt::print("{}", ReadFile(dir / (plan.experiment->name + "." + report::FormatExtension(f.format))));
  for (const auto& p : files.tables) LogInfo("report: wrote {}", p.string());
  for (const auto& p : files.plots) LogInfo("report: wrote {}", p.string());
  if (!f.html) return 0;
  viz::RecomputeOptions ro;
  ro.data_root = eo.data_root;
  ro.vocab_root = eo.vocab_root;
  ro.datasets_dir = eo.datasets_dir;
  ro.threads = eo.threads;
  const fs::path html = viz::WriteExperimentHtml(plan, results, files, dir, ro);
  LogInfo("report: wrote {}", html.string());
  return 0;
}

// The HTML page of `report RESULTS... --html --out DIR`: the table, the plots drawn by this call, a gallery.
void WriteResultsHtml(const ReportFlags& f, const report::ResultTable& table,
                      const std::vector<report::LoadedResult>& results, const std::vector<fs::path>& plots) {
  viz::HtmlReport page;
  page.title = "vprbench report: " + f.name;
  page.subtitle.push_back(fmt::format("{} results", results.size()));
  std::vector<nlohmann::ordered_json> jsons;
  std::vector<fs::path> files;
  for (const auto& r : results) {
    jsons.push_back(r.json);
    if (!r.path.empty()) files.push_back(r.path);
  }
  page.stand_in = viz::AnyStandIn(jsons);
  page.tables.push_back(table);
  page.plots = plots;
  viz::GalleryOptions go;
  go.pictures_dir = fs::path(f.out) / "gallery";
  page.gallery = viz::ResultsGallery(files, go, &page.notes);
  const fs::path html = fs::path(f.out) / (f.name + ".html");
  viz::WriteHtml(html, page);
  LogInfo("report: wrote {}", html.string());
}

int RunReport(const ReportFlags& f) {
  report::FormatExtension(f.format);  // validates --format
  if (f.html && (f.out.empty() || f.inputs.empty()))
    ThrowConfig("report --html needs result files and --out DIR (the page is DIR/{}.html)", f.name);
  if (!f.plot.empty() && f.out.empty()) ThrowConfig("report --plot {} needs --out DIR for the script, data and images", f.plot);
  if (!f.plot.empty() && f.plot != "storage" && f.plot != "time" && f.plot != "both")
    ThrowConfig("report --plot '{}' is not one of storage, time, both", f.plot);
  std::optional<report::PaperReference> paper;
  if (!f.reference.empty()) paper = report::LoadPaperReference(f.reference);
  report::WriteOptions wo;
  wo.reference = ParseStyle(f.ref_style);
  wo.delta = !f.no_delta;
  wo.bold_best = f.bold_best;
  wo.crlf = !f.lf;

  std::vector<report::LoadedResult> results;
  report::ResultTable table;
  if (f.inputs.empty()) {
    if (!paper) ThrowConfig("report: give result files or folders, or --reference FILE to print the paper's table");
    table = report::PaperTable(*paper);
  } else {
    std::vector<fs::path> paths(f.inputs.begin(), f.inputs.end());
    results = report::LoadResults(paths);
    report::TableSpec spec;
    spec.rows = f.rows;
    spec.row_header = f.row_header;
    spec.sections = f.sections;
    spec.column_group = f.group;
    if (!f.columns.empty()) spec.columns = report::ColumnSpec::ParseList(f.columns);
    spec.sort_rows = f.sort;
    spec.caption = f.caption;
    spec.label = f.label;
    if (paper) {
      spec.reference.paper = &*paper;
      spec.reference.method = f.ref_method;
      spec.reference.dataset = f.ref_dataset;
      spec.reference.setting = f.ref_setting;
      for (const auto& a : f.aliases) {
        const size_t eq = a.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == a.size())
          ThrowConfig("report --alias '{}': expected OURS=PAPER (e.g. baidu_mall=Baidu)", a);
        spec.reference.aliases[a.substr(0, eq)] = a.substr(eq + 1);
      }
    }
    table = report::FromResults(results, spec);
    for (const auto& w : table.warnings) LogWarn("{}", w);
  }
  fmt::print("{}", report::Render(table, f.format, wo));

  if (f.out.empty()) return 0;
  EnsureDir(f.out);
  for (const char* fmt_name : {"md", "tex", "csv"}) {
    const fs::path p = fs::path(f.out) / (f.name + "." + fmt_name);
    WriteFileAtomic(p, report::Render(table, fmt_name, wo));
    LogInfo("report: wrote {}", p.string());
  }
  std::vector<fs::path> plots;
  if (f.plot.empty()) {
    if (f.html) WriteResultsHtml(f, table, results, plots);
    return 0;
  }
  if (results.empty()) ThrowConfig("report --plot needs result files (the paper's table alone has no points to plot)");
  std::vector<report::PlotSpec::Axis> axes;
  if (f.plot == "storage" || f.plot == "both") axes.push_back(report::PlotSpec::Axis::kStorage);
  if (f.plot == "time" || f.plot == "both") axes.push_back(report::PlotSpec::Axis::kTime);
  for (const auto axis : axes) {
    report::PlotSpec ps;
    ps.x = axis;
    ps.recall_k = f.recall_k;
    ps.labels = f.rows;
    ps.series = f.series;
    ps.log_x = f.log_x;
    ps.title = f.caption;
    if (!f.paper_points.empty()) {
      if (!paper) ThrowConfig("report --paper-points {} needs --reference FILE", f.paper_points);
      ps.paper = &*paper;
      ps.paper_dataset = f.paper_points;
    }
    const report::PlotOutcome o = report::WritePlot(results, ps, f.out, !f.no_gnuplot);
    if (o.ran) plots.push_back(o.png);
    for (const auto& line : Split(o.message, '\n'))
      if (o.ran || f.no_gnuplot) LogInfo("report: {}", line);
      else LogWarn("report: {}", line);
  }
  if (f.html) WriteResultsHtml(f, table, results, plots);
  return 0;
}

}  // namespace

Command ReportCommand() {
  return {"report", "Recall@K tables (Markdown, LaTeX, CSV) and storage/time plots from run results; the paper's numbers beside ours",
          [](CLI::App& sub) -> std::function<int()> {
            auto f = std::make_shared<ReportFlags>();
            auto eo = std::make_shared<ExperimentRunOptions>();
            sub.add_flag("--stand-in", eo->stand_in, "Experiment reports: the stand-in results (results/stand-in/<experiment>)");
            sub.add_option("--results", eo->out, "Experiment reports: the results folder (default: results/<experiment>)");
            sub.add_option("--data-root", eo->data_root, "Experiment reports: data root (to match results to cells)");
            sub.add_option("--stand-in-dir", eo->stand_in_dir, "Experiment reports: where the stand-in worlds are");
            sub.add_option("inputs", f->inputs, "Result JSON files or folders of them (a folder: every *.json result in it)");
            sub.add_option("--format", f->format, "Table printed to stdout: md, tex or csv")->capture_default_str();
            sub.add_option("--rows", f->rows, "Row key: label, dataset, config, or a dotted path (e.g. options.regions.order)")
                ->capture_default_str();
            sub.add_option("--row-header", f->row_header, "Header of the row-label column");
            sub.add_option("--columns", f->columns,
                           "Comma-separated SOURCE[:FORMAT][=HEADER]: R@K, mAP[-protocol], storage, time, total_time, "
                           "db_segments, dim, or a dotted path; FORMAT pct1, f3, int, bytes, raw, GiB2, ms1, s3 "
                           "(default: R@K for every K of the first result)");
            sub.add_option("--group", f->group, "Repeat the columns for each value of this field (e.g. dataset)");
            sub.add_option("--sections", f->sections, "Separate rows by this field (\\midrule in LaTeX)");
            sub.add_flag("--sort", f->sort, "Rows in natural order of their keys (default: order of first appearance)");
            sub.add_option("--out", f->out, "Write <name>.md, .tex, .csv (and plots) into this folder");
            sub.add_option("--name", f->name, "File stem of the tables written to --out")->capture_default_str();
            sub.add_option("--caption", f->caption, "LaTeX caption (and plot title)");
            sub.add_option("--label", f->label, "LaTeX \\label");
            sub.add_flag("--bold-best", f->bold_best, "Bold the best value of recall (higher) and storage/time (lower) columns");
            sub.add_flag("--lf", f->lf, "CSV with LF line ends (default CRLF, RFC 4180)");
            sub.add_option("--plot", f->plot, "storage | time | both: R@K vs storage or retrieval time per query (needs --out)");
            sub.add_option("--recall-k", f->recall_k, "K of the plots' R@K axis")->capture_default_str();
            sub.add_option("--series", f->series, "Plot one line per value of this field");
            sub.add_flag("--log-x", f->log_x, "Logarithmic x axis in plots");
            sub.add_flag("--no-gnuplot", f->no_gnuplot, "Write the gnuplot script and data only");
            sub.add_flag("--html", f->html,
                         "Also write one self-contained HTML page (tables, plots, a gallery of best / worst / "
                         "disagreeing queries): <out>/<name>.html, or <report dir>/<experiment>.html");
            sub.add_option("--reference", f->reference,
                           "The paper's table (results/paper/NAME.yaml): its numbers beside ours; alone, prints it");
            sub.add_option("--ref-style", f->ref_style, "inline (72.4 (paper 73.1, -0.7)), columns or none")
                ->capture_default_str();
            sub.add_flag("--no-delta", f->no_delta, "Do not print ours - paper");
            sub.add_option("--ref-method", f->ref_method, "Paper method from: row (default), group, section, =TEXT or a dotted path");
            sub.add_option("--ref-dataset", f->ref_dataset,
                           "Paper dataset from: group, =TEXT or a dotted path (default: the group if --group dataset, else dataset.name)");
            sub.add_option("--ref-setting", f->ref_setting,
                           "Paper setting from: =TEXT or a dotted path (printed <last component>=<value>, e.g. order=3)");
            sub.add_option("--alias", f->aliases, "OURS=PAPER name mapping for methods, datasets and settings (repeatable)");
            sub.add_option("--paper-points", f->paper_points, "Add the --reference table's points of this dataset to the plots");
            return [f, eo] {
              if (f->inputs.size() == 1 && (EndsWith(f->inputs[0], ".yaml") || EndsWith(f->inputs[0], ".yml")) &&
                  IsExperimentFile(f->inputs[0]))
                return RunExperimentReport(*f, *eo);
              return RunReport(*f);
            };
          }};
}

}  // namespace vpr::cli
