#include "report/gate.h"

#include <map>
#include <set>

#include "util/error.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr::report {
namespace {

using Json = nlohmann::ordered_json;

// recall.K and map.<protocol>: the metrics the gate watches.
std::map<std::string, double> Metrics(const Json& r) {
  std::map<std::string, double> m;
  if (r.contains("recall"))
    for (const auto& [k, v] : r["recall"].items())
      if (v.is_number()) m["R@" + k] = v.get<double>();
  if (r.contains("map") && r["map"].is_object())
    for (const auto& [k, v] : r["map"].items())
      if (v.is_number()) m["mAP-" + k] = v.get<double>();
  return m;
}

fs::path RelativeResult(const ExperimentPlan& plan, const PlannedCell& c) { return fs::relative(c.result_file, plan.out_dir); }

}  // namespace

Json BaselineOf(const Json& result) {
  Json j = result;
  j.erase("predictions");
  j.erase("first_hit");
  return j;
}

GateOutcome CompareWithBaselines(const ExperimentPlan& plan, const std::vector<Json>& results, const fs::path& dir,
                                 double tolerance) {
  GateOutcome g;
  std::map<std::string, const Json*> by_file;
  std::set<std::string> expected;
  for (const auto& c : plan.cells) expected.insert(RelativeResult(plan, c).string());
  for (const auto& r : results)
    for (const auto& c : plan.cells)
      if (c.cell.label == r.value("label", "") && c.cell.dataset->label == r["cell"].value("dataset", ""))
        by_file[RelativeResult(plan, c).string()] = &r;
  std::set<std::string> seen;
  std::error_code ec;
  if (fs::is_directory(dir, ec))
    for (const auto& f : fs::recursive_directory_iterator(dir)) {
      if (f.path().extension() != ".json") continue;
      const std::string rel = fs::relative(f.path(), dir).string();
      seen.insert(rel);
      const Json base = Json::parse(ReadFile(f.path()));
      const std::string label = base.value("label", rel);
      const std::string dataset = base.contains("dataset") ? base["dataset"].value("name", "") : "";
      const auto it = by_file.find(rel);
      if (it == by_file.end()) {
        g.rows.push_back({label, dataset, "(cell)", std::nullopt, std::nullopt,
                          expected.count(rel) ? "MISSING" : "MISSING (cell no longer in the experiment)"});
        ++g.missing;
        continue;
      }
      const Json& cur = *it->second;
      if (cur.value("config", "") != base.value("config", ""))
        g.rows.push_back({label, dataset, "(config)", std::nullopt, std::nullopt,
                          "config changed: " + base.value("config", "") + " -> " + cur.value("config", "")});
      const auto bm = Metrics(base), cm = Metrics(cur);
      for (const auto& [m, bv] : bm) {
        GateRow row{label, dataset, m, bv, std::nullopt, ""};
        const auto ci = cm.find(m);
        ++g.compared;
        if (ci == cm.end()) {
          row.status = "MISSING";
          ++g.missing;
        } else {
          row.current = ci->second;
          const double d = ci->second - bv;
          row.status = d < -tolerance - 1e-12 ? "DROP" : d > 1e-12 ? "better" : "ok";
          if (row.status == "DROP") ++g.dropped;
        }
        g.rows.push_back(row);
      }
    }
  for (const auto& [rel, r] : by_file)
    if (!seen.count(rel)) {
      g.rows.push_back({r->value("label", ""), (*r)["dataset"].value("name", ""), "(cell)", std::nullopt, std::nullopt,
                        "new (no baseline; --update adds it)"});
      ++g.added;
    }
  return g;
}

std::string GateOutcome::Table(bool all) const {
  std::string out = "| cell | dataset | metric | baseline | current | Δ (points) | status |\n|---|---|---|---:|---:|---:|---|\n";
  size_t shown = 0;
  for (const auto& r : rows) {
    if (!all && r.status == "ok") continue;
    ++shown;
    const bool pct = StartsWith(r.metric, "R@") || StartsWith(r.metric, "mAP");
    auto f = [&](const std::optional<double>& v) { return v ? fmt::format("{:.2f}", pct ? 100 * *v : *v) : std::string("-"); };
    const std::string d = r.baseline && r.current ? fmt::format("{:+.2f}", 100 * (*r.current - *r.baseline)) : "-";
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", r.cell, r.dataset, r.metric, f(r.baseline), f(r.current), d,
                       r.status == "DROP" ? "**DROP**" : r.status);
  }
  if (shown == 0) out += "| (all metrics equal to or better than the baselines) | | | | | | |\n";
  out += fmt::format("\n{} metrics compared: {} dropped beyond the tolerance, {} missing, {} new cells: {}\n", compared,
                     dropped, missing, added, failed() ? "FAILED" : "passed");
  return out;
}

void UpdateBaselines(const ExperimentPlan& plan, const std::vector<Json>& results, const fs::path& dir) {
  std::set<std::string> keep;
  for (const auto& r : results)
    for (const auto& c : plan.cells)
      if (c.cell.label == r.value("label", "") && c.cell.dataset->label == r["cell"].value("dataset", "")) {
        const fs::path rel = RelativeResult(plan, c);
        keep.insert(rel.string());
        EnsureDir((dir / rel).parent_path());
        WriteFileAtomic(dir / rel, BaselineOf(r).dump(1) + "\n");
      }
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> stale;
  for (const auto& f : fs::recursive_directory_iterator(dir))
    if (f.path().extension() == ".json" && !keep.count(fs::relative(f.path(), dir).string())) stale.push_back(f.path());
  for (const auto& p : stale) {
    LogInfo("check --update: removing the baseline of a cell no longer in the experiment: {}", p.string());
    fs::remove(p);
  }
}

}  // namespace vpr::report
