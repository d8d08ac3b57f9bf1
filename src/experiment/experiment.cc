#include "experiment/experiment.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>

#include "experiment/run_file.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

int LineOf(const YAML::Node& n) { return n && n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

// "file:line: message" (line omitted when unknown).
template <typename... Args>
[[noreturn]] void Fail(const fs::path& file, int line, fmt::format_string<Args...> f, Args&&... args) {
  const std::string msg = fmt::format(f, std::forward<Args>(args)...);
  if (line > 0) ThrowConfig("{}:{}: {}", file.string(), line, msg);
  ThrowConfig("{}: {}", file.string(), msg);
}

std::string Text(const YAML::Node& n) {
  if (!n || n.IsNull()) return "";
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// {a: {b: v}} for "a.b".
YAML::Node Nest(const std::string& dotted, const YAML::Node& value) {
  YAML::Node out = YAML::Clone(value);
  const std::vector<std::string> keys = Split(dotted, '.');
  for (auto it = keys.rbegin(); it != keys.rend(); ++it) {
    YAML::Node n(YAML::NodeType::Map);
    n[*it] = out;
    out = n;
  }
  return out;
}

YAML::Node AtPath(const YAML::Node& node, const std::string& dotted) {
  YAML::Node cur = YAML::Clone(node);
  for (const auto& k : Split(dotted, '.')) {
    if (!cur || !cur.IsMap() || !cur[k]) return YAML::Node();
    cur = cur[k];
  }
  return cur;
}

void Flatten(const YAML::Node& n, const std::string& prefix, std::vector<std::pair<std::string, YAML::Node>>* out,
             const std::vector<std::string>& known) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
      // A mapping value under a known leaf (e.g. aggregation_options) is that key's value, not sub-keys.
      const bool known_leaf = std::find(known.begin(), known.end(), key) != known.end() &&
                              std::none_of(known.begin(), known.end(), [&](const std::string& k) { return StartsWith(k, key + "."); });
      if (kv.second.IsMap() && !known_leaf)
        Flatten(kv.second, key, out, known);
      else
        out->push_back({key, kv.first});
    }
  }
}

const std::set<std::string> kTopKeys = {"name",    "description", "paper",     "datasets", "base",     "pipeline",
                                        "methods", "sweep",       "zip",       "include",  "exclude",  "label",
                                        "tolerance", "threads",   "stand_in",  "report",   "limitations"};

void RejectUnknownKeys(const fs::path& file, const YAML::Node& node, const std::set<std::string>& known,
                       const std::string& where) {
  if (!node.IsMap()) Fail(file, LineOf(node), "{}: expected a mapping", where);
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    if (!known.count(k))
      Fail(file, LineOf(kv.first), "unknown key '{}' in {}{}", k, where,
           DidYouMean(k, std::vector<std::string>(known.begin(), known.end())));
  }
}

std::string Str(const fs::path& file, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) Fail(file, LineOf(n), "'{}' must be a string, found '{}'", key, Text(n));
  return n.Scalar();
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::string ClosestMatch(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::string::npos;
  const std::string w = ToLower(word);
  for (const auto& c : candidates) {
    const size_t d = EditDistance(w, ToLower(c));
    if (d < best_d) best_d = d, best = c;
  }
  // Close enough to be a typo: at most a third of the word (and at least 2 edits allowed).
  if (best_d == std::string::npos || best_d > std::max<size_t>(2, word.size() / 3)) return "";
  return best;
}

std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string m = ClosestMatch(word, candidates);
  return m.empty() ? "" : fmt::format(" (did you mean '{}'?)", m);
}

std::vector<std::string> KnownPipelineKeys() {
  std::vector<std::pair<std::string, YAML::Node>> flat;
  std::vector<std::string> keys;
  std::function<void(const YAML::Node&, const std::string&)> walk = [&](const YAML::Node& n, const std::string& p) {
    for (const auto& kv : n) {
      const std::string key = p.empty() ? kv.first.as<std::string>() : p + "." + kv.first.as<std::string>();
      keys.push_back(key);
      if (kv.second.IsMap()) walk(kv.second, key);
    }
  };
  walk(PipelineConfig().ToYaml(), "");
  return keys;
}

namespace {

// Every key of a pipeline node must be a configuration key. Keys missing from the default configuration's
// YAML are accepted when PipelineConfig::FromYaml accepts them (keys that exist only in some variants).
void CheckPipelineKeys(const fs::path& file, const YAML::Node& node, const std::string& where, int fallback_line = 0,
                       const std::set<std::string>& skip = {}) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) Fail(file, LineOf(node), "{}: expected a mapping of pipeline keys", where);
  static const std::vector<std::string> known = KnownPipelineKeys();
  std::vector<std::pair<std::string, YAML::Node>> flat;
  Flatten(node, "", &flat, known);
  for (const auto& [key, mark] : flat) {
    if (skip.count(key) || std::find(known.begin(), known.end(), key) != known.end()) continue;
    try {
      PipelineConfig::FromYaml(Nest(key, AtPath(node, key)));
      continue;
    } catch (const ConfigError& e) {
      if (std::string(e.what()).find("unknown key") == std::string::npos) continue;  // a value error: later
    }
    Fail(file, LineOf(mark) > 0 ? LineOf(mark) : fallback_line, "unknown pipeline key '{}' in {}{}", key, where,
         DidYouMean(key, known));
  }
}

// Splits dotted keys of an axis/rule into pipeline keys and `dataset.` descriptor keys and checks them.
void CheckAxisKey(const fs::path& file, const std::string& key, const YAML::Node& mark, const YAML::Node& sample) {
  if (StartsWith(key, "dataset.")) return;  // descriptor keys: checked by LoadDataset
  if (key.empty()) Fail(file, LineOf(mark), "empty axis key");
  CheckPipelineKeys(file, Nest(key, sample), "an axis or rule", LineOf(mark));
}

ExperimentDataset ParseDataset(const fs::path& file, const YAML::Node& n) {
  ExperimentDataset d;
  d.line = LineOf(n);
  if (n.IsScalar()) {
    d.name = n.Scalar();
    d.descriptor = YAML::Node(d.name);
    // A descriptor file: results go to a folder named by its stem.
    if (EndsWith(d.name, ".yaml") || EndsWith(d.name, ".yml")) d.name = fs::path(d.name).stem().string();
  } else if (n.IsMap()) {
    RejectUnknownKeys(file, n, {"dataset", "paper", "label", "descriptor", "pipeline"}, "a datasets entry");
    if (!n["dataset"]) Fail(file, d.line, "a datasets entry needs 'dataset: NAME'");
    d.name = Str(file, n["dataset"], "dataset");
    if (n["descriptor"]) {
      if (!n["descriptor"].IsMap()) Fail(file, LineOf(n["descriptor"]), "'descriptor' must be a mapping of descriptor keys");
      d.descriptor = YAML::Clone(n["descriptor"]);
      d.descriptor["extends"] = d.name;
    } else {
      d.descriptor = YAML::Node(d.name);
    }
    if (n["paper"]) d.paper = Str(file, n["paper"], "paper");
    if (n["label"]) d.label = Str(file, n["label"], "label");
    if (n["pipeline"]) {
      CheckPipelineKeys(file, n["pipeline"], "the pipeline of dataset '" + d.name + "'");
      d.pipeline = YAML::Clone(n["pipeline"]);
    }
  } else {
    Fail(file, d.line, "a datasets entry is a name or a mapping {{dataset, paper, label, descriptor, pipeline}}");
  }
  if (d.paper.empty()) d.paper = d.name;
  if (d.label.empty()) d.label = d.paper;
  return d;
}

ExperimentMethod ParseMethod(const fs::path& file, const YAML::Node& n) {
  ExperimentMethod m;
  m.line = LineOf(n);
  if (!n.IsMap() || !n["name"]) Fail(file, m.line, "a methods entry is a mapping with 'name' and pipeline keys");
  m.name = Str(file, n["name"], "name");
  if (n["paper"]) m.paper = Str(file, n["paper"], "paper");
  if (n["label"]) m.label = Str(file, n["label"], "label");
  if (n["setting"]) m.setting = Str(file, n["setting"], "setting");
  if (m.paper.empty()) m.paper = m.name;
  m.pipeline = YAML::Node(YAML::NodeType::Map);
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (k == "name" || k == "paper" || k == "label" || k == "setting") continue;
    m.pipeline[k] = YAML::Clone(kv.second);
  }
  CheckPipelineKeys(file, n, "method '" + m.name + "'", m.line, {"name", "paper", "label", "setting"});
  return m;
}

ExperimentRule ParseRule(const fs::path& file, const YAML::Node& n, const char* what) {
  ExperimentRule r;
  r.line = LineOf(n);
  if (!n.IsMap()) Fail(file, r.line, "an {} entry is a mapping of keys to values", what);
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (k == "method") r.method = Str(file, kv.second, k);
    else if (k == "dataset") r.dataset = Str(file, kv.second, k);
    else if (k == "label") r.label = Str(file, kv.second, k);
    else {
      CheckAxisKey(file, k, kv.first, kv.second);
      r.keys.push_back({k, YAML::Clone(kv.second)});
    }
  }
  return r;
}

ExperimentPlot ParsePlot(const fs::path& file, const YAML::Node& n) {
  ExperimentPlot p;
  p.line = LineOf(n);
  RejectUnknownKeys(file, n, {"kind", "x", "along", "label", "recall_k", "max_k", "name", "title", "paper_points"},
                    "a report.plots entry");
  if (!n["kind"]) Fail(file, p.line, "a plot needs 'kind' (storage, time, axis, recall_at_k)");
  p.kind = Str(file, n["kind"], "kind");
  const std::vector<std::string> kinds = {"storage", "time", "axis", "recall_at_k"};
  if (std::find(kinds.begin(), kinds.end(), p.kind) == kinds.end())
    Fail(file, LineOf(n["kind"]), "plot kind '{}' is not one of storage, time, axis, recall_at_k{}", p.kind,
         DidYouMean(p.kind, kinds));
  if (n["x"]) p.x = Str(file, n["x"], "x");
  if (n["along"]) p.along = Str(file, n["along"], "along");
  if (n["label"]) p.point_label = Str(file, n["label"], "label");
  if (p.point_label.empty()) p.point_label = p.along;
  if (n["name"]) p.name = Str(file, n["name"], "name");
  if (n["title"]) p.title = Str(file, n["title"], "title");
  if (n["paper_points"]) p.paper_points = Str(file, n["paper_points"], "paper_points");
  try {
    if (n["recall_k"]) p.recall_k = n["recall_k"].as<int>();
    if (n["max_k"]) p.max_k = n["max_k"].as<int>();
  } catch (const YAML::Exception&) {
    Fail(file, p.line, "recall_k and max_k must be integers");
  }
  if (p.recall_k < 1 || p.max_k < 1) Fail(file, p.line, "recall_k and max_k must be >= 1");
  if (p.kind == "axis" && p.x.empty()) Fail(file, p.line, "an axis plot needs 'x: AXIS_KEY'");
  return p;
}

void ParseReport(const fs::path& file, const YAML::Node& n, ExperimentReport* r) {
  RejectUnknownKeys(file, n, {"rows", "group", "sections", "columns", "row_header", "setting", "caption", "bold_best", "plots"},
                    "report");
  if (n["rows"]) r->rows = Str(file, n["rows"], "rows");
  if (n["group"]) r->group = Str(file, n["group"], "group");
  if (n["sections"]) r->sections = Str(file, n["sections"], "sections");
  if (n["row_header"]) r->row_header = Str(file, n["row_header"], "row_header");
  if (n["setting"]) r->setting = Str(file, n["setting"], "setting");
  if (n["caption"]) r->caption = Str(file, n["caption"], "caption");
  if (n["bold_best"]) r->bold_best = n["bold_best"].as<bool>();
  if (n["columns"]) {
    if (!n["columns"].IsSequence()) Fail(file, LineOf(n["columns"]), "report.columns must be a list, e.g. [R@1, R@5]");
    r->columns.clear();
    for (const auto& c : n["columns"]) {
      // "R@1", or {column: "db_segments:int=NumSegDb", paper: NumSegDb} naming the paper's metric.
      if (c.IsMap()) {
        RejectUnknownKeys(file, c, {"column", "paper"}, "a report.columns entry");
        if (!c["column"]) Fail(file, LineOf(c), "a report.columns mapping needs 'column'");
        r->columns.push_back(Str(file, c["column"], "column"));
        r->column_metrics.push_back(c["paper"] ? Str(file, c["paper"], "paper") : "");
      } else {
        r->columns.push_back(Str(file, c, "columns"));
        r->column_metrics.push_back("");
      }
    }
  }
  if (n["plots"]) {
    if (!n["plots"].IsSequence()) Fail(file, LineOf(n["plots"]), "report.plots must be a list");
    for (const auto& p : n["plots"]) r->plots.push_back(ParsePlot(file, p));
  }
}

// A run file (docs/config.md) as an experiment: its dataset, its pipeline as the base, each variant an
// include cell with its label (so `plan` and the report read today's run files too).
YAML::Node RunFileAsExperiment(const fs::path& file, const YAML::Node& doc) {
  RejectUnknownKeys(file, doc, {"name", "description", "dataset", "data_root", "vocab_root", "pipeline", "variants", "output", "threads"},
                    "the run file");
  YAML::Node e(YAML::NodeType::Map);
  for (const char* k : {"name", "description", "threads"})
    if (doc[k]) e[k] = doc[k];
  YAML::Node ds = doc["dataset"];
  if (ds.IsScalar() && (EndsWith(ds.Scalar(), ".yaml") || EndsWith(ds.Scalar(), ".yml"))) {
    const fs::path p = ds.Scalar();
    const fs::path beside = fs::absolute(file).parent_path() / p;
    ds = YAML::Node(p.is_relative() && PathExists(beside) ? beside.string() : p.string());
  }
  if (!ds.IsScalar()) Fail(file, LineOf(ds), "plan reads run files whose dataset is a name or a descriptor path");
  e["datasets"].push_back(ds);
  if (doc["pipeline"]) e["base"] = doc["pipeline"];
  if (doc["variants"]) {
    for (const auto& v : doc["variants"]) {
      YAML::Node cell(YAML::NodeType::Map);
      for (const auto& kv : v) {
        const std::string k = kv.first.as<std::string>();
        if (k == "label") { cell["label"] = kv.second; continue; }
        std::vector<std::pair<std::string, YAML::Node>> flat;
        YAML::Node one(YAML::NodeType::Map);
        one[k] = kv.second;
        Flatten(one, "", &flat, {});
        for (const auto& [key, mark] : flat) cell[key] = AtPath(one, key);
      }
      e["include"].push_back(cell);
    }
    e["methods"].push_back(YAML::Load("{name: base}"));
    e["exclude"].push_back(YAML::Load("{method: base}"));  // the variants are the cells
  }
  e["report"]["rows"] = "label";
  return e;
}

}  // namespace

bool IsExperimentDocument(const YAML::Node& doc) {
  return doc.IsMap() && (doc["datasets"] || doc["methods"] || doc["sweep"] || doc["zip"]);
}

bool IsExperimentFile(const fs::path& file) {
  try {
    return IsExperimentDocument(YAML::Load(ReadFile(file)));
  } catch (const YAML::Exception&) {
    return false;
  }
}

namespace {
Experiment LoadExperimentUnguarded(const fs::path& file) {
  YAML::Node doc;
  try {
    doc = YAML::Load(ReadFile(file));
  } catch (const YAML::Exception& e) {
    Fail(file, e.mark.line + 1, "YAML error (column {}): {}", e.mark.column + 1, e.msg);
  }
  if (!doc.IsMap()) Fail(file, 0, "expected a mapping with at least 'datasets'");
  if (!IsExperimentDocument(doc) && doc["dataset"]) doc = RunFileAsExperiment(file, doc);
  RejectUnknownKeys(file, doc, kTopKeys, "the experiment");
  Experiment e;
  e.file = file;
  e.name = doc["name"] ? Str(file, doc["name"], "name") : file.stem().string();
  if (doc["description"]) e.description = Str(file, doc["description"], "description");
  if (doc["paper"]) e.paper = Str(file, doc["paper"], "paper");
  if (!doc["datasets"]) Fail(file, 0, "'datasets' is required (a list of dataset names)");
  const YAML::Node ds = doc["datasets"];
  if (ds.IsScalar()) e.datasets.push_back(ParseDataset(file, ds));
  else if (ds.IsSequence())
    for (const auto& d : ds) e.datasets.push_back(ParseDataset(file, d));
  else
    Fail(file, LineOf(ds), "'datasets' must be a name or a list");
  if (e.datasets.empty()) Fail(file, LineOf(ds), "'datasets' is empty");
  std::set<std::string> seen;
  for (const auto& d : e.datasets)
    if (!seen.insert(d.name).second) Fail(file, d.line, "dataset '{}' is listed twice", d.name);
  if (doc["base"] && doc["pipeline"]) Fail(file, LineOf(doc["pipeline"]), "give 'base' or 'pipeline', not both");
  e.base = doc["base"] ? YAML::Clone(doc["base"]) : doc["pipeline"] ? YAML::Clone(doc["pipeline"]) : YAML::Node(YAML::NodeType::Map);
  if (e.base.IsNull()) e.base = YAML::Node(YAML::NodeType::Map);
  CheckPipelineKeys(file, doc["base"] ? doc["base"] : doc["pipeline"], "base");
  if (doc["methods"]) {
    if (!doc["methods"].IsSequence()) Fail(file, LineOf(doc["methods"]), "'methods' must be a list");
    for (const auto& m : doc["methods"]) e.methods.push_back(ParseMethod(file, m));
    std::set<std::string> names;
    for (const auto& m : e.methods)
      if (!names.insert(m.name).second) Fail(file, m.line, "method '{}' is listed twice", m.name);
  }
  auto add_axis = [&](const std::vector<std::pair<std::string, YAML::Node>>& kv, int line) {
    ExperimentAxis a;
    a.line = line;
    size_t n = 0;
    for (const auto& [key, list] : kv) {
      if (!list.IsSequence() || list.size() == 0)
        Fail(file, LineOf(list), "axis '{}' needs a non-empty list of values", key);
      if (!a.keys.empty() && list.size() != n)
        Fail(file, LineOf(list), "zipped keys must have lists of equal length: '{}' has {}, '{}' has {}", a.keys[0], n,
             key, list.size());
      n = list.size();
      for (const auto& v : list)
        if (!v.IsNull()) CheckAxisKey(file, key, list, v);
      a.keys.push_back(key);
    }
    a.values.resize(n);
    for (size_t i = 0; i < n; ++i)
      for (const auto& [key, list] : kv) a.values[i].push_back(YAML::Clone(list[i]));
    e.axes.push_back(std::move(a));
  };
  if (doc["sweep"]) {
    if (!doc["sweep"].IsMap()) Fail(file, LineOf(doc["sweep"]), "'sweep' must map keys to lists of values");
    for (const auto& kv : doc["sweep"]) add_axis({{kv.first.as<std::string>(), kv.second}}, LineOf(kv.first));
  }
  if (doc["zip"]) {
    if (!doc["zip"].IsSequence()) Fail(file, LineOf(doc["zip"]), "'zip' must be a list of groups (mappings of keys to lists)");
    for (const auto& g : doc["zip"]) {
      if (!g.IsMap()) Fail(file, LineOf(g), "a zip group maps keys to lists of equal length");
      std::vector<std::pair<std::string, YAML::Node>> kv;
      for (const auto& p : g) kv.push_back({p.first.as<std::string>(), p.second});
      add_axis(kv, LineOf(g));
    }
  }
  for (const char* what : {"include", "exclude"}) {
    if (!doc[what]) continue;
    if (!doc[what].IsSequence()) Fail(file, LineOf(doc[what]), "'{}' must be a list", what);
    for (const auto& r : doc[what]) (std::string(what) == "include" ? e.include : e.exclude).push_back(ParseRule(file, r, what));
  }
  auto known_method = [&](const ExperimentRule& r) {
    if (r.method.empty()) return;
    std::vector<std::string> names;
    for (const auto& m : e.methods) names.push_back(m.name);
    if (std::find(names.begin(), names.end(), r.method) == names.end())
      Fail(file, r.line, "method '{}' is not one of the experiment's methods{}", r.method, DidYouMean(r.method, names));
  };
  auto known_dataset = [&](const ExperimentRule& r) {
    if (r.dataset.empty()) return;
    std::vector<std::string> names;
    for (const auto& d : e.datasets) names.push_back(d.name);
    if (std::find(names.begin(), names.end(), r.dataset) == names.end())
      Fail(file, r.line, "dataset '{}' is not one of the experiment's datasets{}", r.dataset, DidYouMean(r.dataset, names));
  };
  for (const auto* rules : {&e.include, &e.exclude})
    for (const auto& r : *rules) known_method(r), known_dataset(r);
  if (doc["label"]) e.label_template = Str(file, doc["label"], "label");
  try {
    if (doc["tolerance"]) e.tolerance = doc["tolerance"].as<double>();
    if (doc["threads"]) e.threads = doc["threads"].as<int>();
  } catch (const YAML::Exception&) {
    Fail(file, LineOf(doc["tolerance"] ? doc["tolerance"] : doc["threads"]), "tolerance must be a number, threads an integer");
  }
  if (e.tolerance < 0 || e.tolerance > 1) Fail(file, LineOf(doc["tolerance"]), "tolerance {} is not in [0, 1]", e.tolerance);
  if (const YAML::Node si = doc["stand_in"]) {
    RejectUnknownKeys(file, si, {"world", "pipeline"}, "stand_in");
    if (si["world"]) e.stand_in_world = YAML::Clone(si["world"]);
    if (si["pipeline"]) {
      CheckPipelineKeys(file, si["pipeline"], "stand_in.pipeline");
      e.stand_in_pipeline = YAML::Clone(si["pipeline"]);
    }
  }
  if (doc["limitations"]) {
    const YAML::Node l = doc["limitations"];
    if (l.IsScalar()) e.limitations.push_back(l.Scalar());
    else
      for (const auto& x : l) e.limitations.push_back(Str(file, x, "limitations"));
  }
  if (doc["report"]) ParseReport(file, doc["report"], &e.report);
  // Report keys must name something a cell has.
  std::vector<std::string> report_keys = {"method", "dataset", "label", "none", ""};
  for (const auto& a : e.axes) report_keys.insert(report_keys.end(), a.keys.begin(), a.keys.end());
  for (const auto& r : e.include)
    for (const auto& [k, v] : r.keys) report_keys.push_back(k);
  for (const std::string* k : {&e.report.rows, &e.report.group, &e.report.sections})
    if (std::find(report_keys.begin(), report_keys.end(), *k) == report_keys.end())
      Fail(file, LineOf(doc["report"]), "report key '{}' is not method, dataset, label or an axis key{}", *k,
           DidYouMean(*k, report_keys));
  return e;
}
}  // namespace

Experiment LoadExperiment(const fs::path& file) {
  try {
    return LoadExperimentUnguarded(file);
  } catch (const YAML::Exception& e) {
    // A value of the wrong type or form, found by a yaml-cpp conversion.
    Fail(file, e.mark.is_null() ? 0 : e.mark.line + 1, "{} (a value of the wrong type or form)", e.msg);
  }
}

std::string ExperimentCell::Value(const std::string& key) const {
  if (key == "method") return method;
  if (key == "dataset") return dataset ? dataset->label : "";
  if (key == "label") return label;
  if (key.empty() || key == "none") return "";
  for (const auto& [k, v] : axes)
    if (k == key) return v;
  if (StartsWith(key, "dataset.")) return Text(AtPath(descriptor.IsMap() ? descriptor : YAML::Node(), key.substr(8)));
  return Text(AtPath(pipeline, key));
}

namespace {

std::string Expand(const std::string& tmpl, const ExperimentCell& c) {
  std::string out;
  for (size_t i = 0; i < tmpl.size(); ++i) {
    if (tmpl[i] == '{') {
      const size_t j = tmpl.find('}', i);
      if (j != std::string::npos) {
        out += c.Value(tmpl.substr(i + 1, j - i - 1));
        i = j;
        continue;
      }
    }
    out += tmpl[i];
  }
  return out;
}

std::string ShortKey(const std::string& key) {
  const size_t dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

}  // namespace

std::vector<ExperimentCell> ExpandExperiment(const Experiment& e, const std::vector<std::string>& overrides,
                                             const YAML::Node& extra, std::vector<UnavailableCell>* unavailable) {
  std::vector<ExperimentCell> cells;
  std::vector<ExperimentMethod> methods = e.methods;
  ExperimentMethod plain;
  plain.pipeline = YAML::Node(YAML::NodeType::Map);
  if (methods.empty()) methods.push_back(plain);

  auto excluded = [&](const ExperimentCell& c) {
    for (const auto& r : e.exclude) {
      if (!r.method.empty() && r.method != c.method) continue;
      if (!r.dataset.empty() && r.dataset != c.dataset->name) continue;
      bool all = true;
      for (const auto& [k, v] : r.keys)
        if (c.Value(k) != Text(v)) all = false;
      if (all) return true;
    }
    return false;
  };

  auto make = [&](const ExperimentDataset& ds, const ExperimentMethod& m,
                  const std::vector<std::pair<std::string, YAML::Node>>& assign, const std::string& label_tmpl,
                  int line) {
    ExperimentCell c;
    c.dataset = &ds;
    c.method = m.name;
    c.method_paper = m.paper;
    YAML::Node node = MergeYaml(e.base, ds.pipeline);
    node = MergeYaml(node, m.pipeline);
    c.descriptor = YAML::Clone(ds.descriptor);
    for (const auto& [key, value] : assign) {
      c.axes.push_back({key, Text(value)});
      if (value.IsNull()) continue;
      if (StartsWith(key, "dataset.")) {
        YAML::Node d = c.descriptor.IsMap() ? c.descriptor : YAML::Node(YAML::NodeType::Map);
        if (!c.descriptor.IsMap()) d["extends"] = ds.name;
        c.descriptor = MergeYaml(d, Nest(key.substr(8), value));
      } else {
        node = MergeYaml(node, Nest(key, value));
      }
    }
    if (extra && extra.IsMap()) node = MergeYaml(node, extra);
    for (const auto& o : overrides) node = MergeYaml(node, ParseOverride(o));
    c.pipeline = node;
    const std::string& tmpl = !label_tmpl.empty() ? label_tmpl : !m.label.empty() ? m.label : e.label_template;
    if (!tmpl.empty()) {
      c.label = Expand(tmpl, c);
    } else {
      std::vector<std::string> parts;
      if (!c.method.empty()) parts.push_back(c.method);
      for (const auto& [k, v] : c.axes) {
        bool varies = false;
        for (const auto& a : e.axes)
          if (std::find(a.keys.begin(), a.keys.end(), k) != a.keys.end()) varies = a.values.size() > 1;
        if (varies && !v.empty()) parts.push_back(ShortKey(k) + "=" + v);
      }
      c.label = parts.empty() ? (e.name) : Join(parts, " ");
    }
    c.row = c.Value(e.report.rows);
    c.group = e.report.group == "none" ? "" : c.Value(e.report.group);
    c.section = c.Value(e.report.sections);
    const std::string setting = m.setting.empty() ? e.report.setting : m.setting;
    c.paper_setting = setting.empty() ? "" : Expand(setting, c);
    c.result = fs::path(ds.name) / (Slug(c.label) + ".json");
    if (excluded(c)) return std::optional<ExperimentCell>();
    try {
      c.config = PipelineConfig::FromYaml(node);
    } catch (const ConfigError& err) {
      // Point at the axis whose value the message names, if any.
      const std::string what = err.what();
      if (unavailable && what.find("not implemented in this build") != std::string::npos) {
        unavailable->push_back({c.label, ds.name, what});
        return std::optional<ExperimentCell>();
      }
      for (const auto& a : e.axes)
        for (const auto& k : a.keys)
          if (what.find(ShortKey(k)) != std::string::npos) line = a.line;
      Fail(e.file, line, "cell '{}' (dataset {}): {}", c.label, ds.name, what);
    }
    c.canonical = c.config.CanonicalString();
    c.descriptor_key = c.config.DescriptorKey();
    return std::optional<ExperimentCell>(std::move(c));
  };

  // The cross product is counted before it is built: a short file can name billions of cells.
  constexpr uint64_t kMaxCells = 100000;
  uint64_t product = e.datasets.size() * methods.size();
  for (const auto& a : e.axes)
    if (__builtin_mul_overflow(product, a.values.size(), &product)) product = UINT64_MAX;
  if (product > kMaxCells)
    Fail(e.file, e.axes.empty() ? 0 : e.axes[0].line, "the experiment expands to {} cells, more than {} (datasets x "
         "methods x axis values)", product == UINT64_MAX ? std::string("over 2^64") : std::to_string(product), kMaxCells);
  for (const auto& ds : e.datasets) {
    for (const auto& m : methods) {
      if (product == 0) break;  // an axis without values: no cells
      // Cartesian product of the axes, first axis slowest.
      std::vector<size_t> idx(e.axes.size(), 0);
      for (bool more = true; more;) {
        std::vector<std::pair<std::string, YAML::Node>> assign;
        for (size_t a = 0; a < e.axes.size(); ++a)
          for (size_t k = 0; k < e.axes[a].keys.size(); ++k) assign.push_back({e.axes[a].keys[k], e.axes[a].values[idx[a]][k]});
        auto c = make(ds, m, assign, "", m.line ? m.line : (e.axes.empty() ? 0 : e.axes[0].line));
        if (c) cells.push_back(std::move(*c));
        more = false;
        for (size_t a = e.axes.size(); a-- > 0;) {
          if (++idx[a] < e.axes[a].values.size()) {
            more = true;
            break;
          }
          idx[a] = 0;
        }
      }
    }
    for (const auto& r : e.include) {
      if (!r.dataset.empty() && r.dataset != ds.name) continue;
      const ExperimentMethod* m = &plain;
      for (const auto& x : methods)
        if (!r.method.empty() && x.name == r.method) m = &x;
      auto c = make(ds, *m, r.keys, r.label, r.line);
      if (c) cells.push_back(std::move(*c));
    }
  }
  // Result files are named by labels: they must stay distinct per dataset.
  std::map<std::string, std::string> files;
  for (const auto& c : cells) {
    const auto [it, fresh] = files.emplace(c.result.string(), c.label);
    if (!fresh)
      Fail(e.file, 0, "cells '{}' and '{}' would both write '{}'; set `label` to a template naming the swept keys, e.g. \"{{method}} {{regions.order}}\"",
           it->second, c.label, c.result.string());
  }
  if (cells.empty() && (!unavailable || unavailable->empty()))
    Fail(e.file, 0, "the experiment expands to no cell (every cell excluded?)");
  return cells;
}

}  // namespace vpr
