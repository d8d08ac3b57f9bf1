#include "viz/html.h"

#include <fmt/format.h>

#include <optional>

#include "report/results.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "viz/draw.h"

namespace vpr::viz {

using report::EscapeHtml;

std::string Base64(std::string_view in) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i < in.size()) {
    const bool two = i + 1 < in.size();
    const uint32_t v = (uint8_t(in[i]) << 16) | (two ? uint8_t(in[i + 1]) << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string DataUri(std::string_view bytes, std::string_view mime) {
  return fmt::format("data:{};base64,{}", mime, Base64(bytes));
}

namespace {

constexpr const char* kStyle = R"(body{font-family:sans-serif;margin:24px;color:#222;max-width:1800px}
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}
.standin{background:#fff3cd;border:1px solid #e0b000;padding:8px 12px;font-weight:bold}
table.results{border-collapse:collapse;margin:8px 0}table.results td,table.results th{border:1px solid #bbb;padding:3px 8px}
table.results caption{caption-side:top;text-align:left;font-style:italic;padding:4px 0}
tr.section th,tr.section td{border-top:3px double #666}
figure{margin:12px 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#555}
figure.plot{display:inline-block;width:48%;margin-right:1%;vertical-align:top}
.note{color:#555;font-size:.9em})";

std::string Figure(std::string_view png, const std::string& caption, const std::string& cls) {
  return fmt::format("<figure class=\"{}\"><img alt=\"{}\" src=\"{}\"><figcaption>{}</figcaption></figure>\n", cls,
                     EscapeHtml(caption), DataUri(png, "image/png"), EscapeHtml(caption));
}

}  // namespace

std::string RenderHtml(const HtmlReport& r) {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                    EscapeHtml(r.title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  out += "<h1>" + EscapeHtml(r.title) + "</h1>\n";
  for (const auto& s : r.subtitle) out += "<p>" + EscapeHtml(s) + "</p>\n";
  if (r.stand_in)
    out += "<p class=\"standin\" id=\"stand-in\">Stand-in results: these numbers come from seeded synthetic "
           "stand-in worlds, not from the real datasets. They test the pipeline; they are not reproductions.</p>\n";
  out += "<h2>Tables</h2>\n";
  report::WriteOptions wo;
  wo.bold_best = true;  // as the Markdown report marks them
  for (const auto& t : r.tables) out += report::ToHtml(t, wo);
  if (!r.plots.empty()) out += "<h2>Plots</h2>\n";
  for (const auto& p : r.plots) {
    if (p.extension() != ".png" || !PathExists(p)) continue;
    out += Figure(ReadFile(p), p.stem().string(), "plot");
  }
  out += "<h2>Gallery</h2>\n";
  for (const auto& g : r.gallery) {
    const std::vector<uint8_t> png = EncodePng(g.picture);
    out += Figure(std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), g.caption, "gallery");
  }
  if (r.gallery.empty()) out += "<p class=\"note\">No qualitative pictures.</p>\n";
  for (const auto& n : r.notes) out += "<p class=\"note\">" + EscapeHtml(n) + "</p>\n";
  return out + "</body>\n</html>\n";
}

void WriteHtml(const fs::path& path, const HtmlReport& r) {
  if (path.has_parent_path()) EnsureDir(path.parent_path());
  WriteFileAtomic(path, RenderHtml(r));
}

bool AnyStandIn(const std::vector<nlohmann::ordered_json>& results) {
  for (const auto& j : results)
    if (j.contains("stand_in") && j["stand_in"].is_boolean() && j["stand_in"].get<bool>()) return true;
  return false;
}

namespace {

double RecallAt1(const nlohmann::ordered_json& j) {
  const auto* v = report::FindPath(j, "recall.1");
  return v && v->is_number() ? v->get<double>() : -1.0;
}

bool GlobalRow(const nlohmann::ordered_json& j) {
  const auto* s = report::FindPath(j, "options.regions.source");
  return s && s->is_string() && (*s == "global" || *s == "precomputed");
}

}  // namespace

std::vector<GalleryItem> ResultsGallery(const std::vector<fs::path>& files, const GalleryOptions& o,
                                        std::vector<std::string>* notes) {
  std::vector<nlohmann::ordered_json> results;
  for (const auto& f : files) results.push_back(report::LoadResult(f).json);
  if (results.empty()) return {};
  size_t baseline = 0;
  for (size_t i = 0; i < results.size(); ++i)
    if (GlobalRow(results[i])) {
      baseline = i;
      break;
    }
  std::optional<size_t> best;
  for (int pass = 0; pass < 2 && !best; ++pass)
    for (size_t i = 0; i < results.size(); ++i) {
      if (results.size() > 1 && i == baseline) continue;
      const PipelineConfig c = PipelineConfig::FromCanonicalString(results[i].at("config").get<std::string>());
      if (pass == 0 && !OverlayUnavailableReason(c).empty()) continue;
      if (!best || RecallAt1(results[i]) > RecallAt1(results[*best])) best = i;
    }
  if (!best) best = baseline;
  const RecomputedRun run = Recompute(files[*best], o.recompute);
  std::optional<RecomputedRun> base;
  if (*best != baseline) base = Recompute(files[baseline], o.recompute);
  ShowOptions pick = o.show;
  pick.best = o.best;
  pick.worst = o.worst;
  std::vector<ChosenQuery> chosen = ChooseQueries(run.result, base ? &base->result : nullptr, pick);
  std::vector<GalleryItem> out;
  int disagreements = 0;
  for (const auto& c : chosen) {
    if (c.kind == "disagree" && ++disagreements > o.disagree) continue;
    GalleryItem item;
    item.picture = QueryPictureOf(run, c.query, o.show).image;
    const int hit = run.result["first_hit"].at(c.query).get<int>();
    if (c.kind == "disagree") {
      item.picture = VConcat({item.picture, QueryPictureOf(*base, c.query, o.show).image}, 20);
      item.caption = fmt::format("Disagreement {}: query {} is {} at R@1 by {} and {} by the baseline {}", c.order, c.query,
                                 hit == 0 ? "right" : "wrong", run.label, hit == 0 ? "wrong" : "right", base->label);
    } else {
      item.caption = fmt::format("{} query {} of {} (first positive at rank {})", c.kind == "best" ? "Best" : "Worst",
                                 c.order, run.label, hit < 0 ? std::string("none") : std::to_string(hit + 1));
    }
    if (!o.pictures_dir.empty()) {
      item.file = o.pictures_dir / fmt::format("q{:04d}-{}-{}.png", c.query, c.kind, c.order);
      WritePng(item.file, item.picture);
    }
    out.push_back(std::move(item));
  }
  if (notes) {
    notes->push_back(fmt::format("Gallery: {} (the best segment row, R@1 {:.1f}){}", run.label, 100 * RecallAt1(run.result),
                                 base ? fmt::format(" against the baseline row {} (R@1 {:.1f})", base->label,
                                                    100 * RecallAt1(base->result))
                                      : std::string()));
    if (base && disagreements == 0) notes->push_back("The two rows agree at R@1 on every query.");
    notes->push_back("Matched segment pairs are recomputed from the caches with the row's configuration.");
  }
  return out;
}

fs::path WriteExperimentHtml(const ExperimentPlan& plan, const std::vector<nlohmann::ordered_json>& results,
                             const report::ExperimentReportFiles& files, const fs::path& dir,
                             const RecomputeOptions& recompute) {
  HtmlReport page;
  page.title = "vprbench: " + plan.experiment->name;
  if (!plan.experiment->description.empty()) page.subtitle.push_back(plan.experiment->description);
  page.subtitle.push_back(fmt::format("{} cells, {} with results, in {}", plan.cells.size(), results.size(),
                                      plan.out_dir.string()));
  page.stand_in = plan.stand_in || AnyStandIn(results);
  page.tables.push_back(report::ExperimentTable(plan, results));
  page.plots = files.plots;
  std::vector<fs::path> result_files;
  for (const auto& c : plan.cells)
    if (PathExists(c.result_file)) result_files.push_back(c.result_file);
  GalleryOptions go;
  go.recompute = recompute;
  go.pictures_dir = dir / "gallery";
  page.gallery = ResultsGallery(result_files, go, &page.notes);
  const fs::path html = dir / (plan.experiment->name + ".html");
  WriteHtml(html, page);
  return html;
}

}  // namespace vpr::viz
