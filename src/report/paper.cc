#include "report/paper.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <set>

#include "util/error.h"
#include "util/fs.h"
#include "util/natsort.h"
#include "util/strings.h"

namespace vpr::report {

namespace {

constexpr std::string_view kSchema = "vprbench-paper-table/1";
const std::set<std::string> kUnits = {"percent", "count", "ratio", "GiB", "ms", "s", "text"};
const std::set<std::string> kEntryKeys = {"method", "dataset", "setting", "metric", "value", "text", "printed", "mark"};
const std::set<std::string> kMarks = {"bold", "underline", "italic", "bold+underline", "bold+italic"};
const std::set<std::string> kAliasFields = {"method", "dataset", "setting", "metric"};

int Line(const YAML::Node& n) { return n.Mark().line + 1; }

std::string Scalar(const YAML::Node& n, const fs::path& path, std::string_view what) {
  if (!n.IsScalar()) ThrowInput("{}:{}: '{}' must be a string", path.string(), Line(n), what);
  return n.Scalar();
}

std::string Optional(const YAML::Node& parent, const char* key, const fs::path& path) {
  const YAML::Node n = parent[key];
  if (!n || n.IsNull()) return "";
  return Scalar(n, path, key);
}

std::string Required(const YAML::Node& parent, const char* key, const fs::path& path, int line) {
  const YAML::Node n = parent[key];
  if (!n) ThrowInput("{}:{}: missing key '{}'", path.string(), line, key);
  if (n.IsNull()) return "";
  return Scalar(n, path, key);
}

std::string AliasKey(const PaperReference& ref, std::string_view field, std::string_view name) {
  const std::string k = NormalizeKey(name);
  const auto f = ref.aliases.find(std::string(field));
  if (f == ref.aliases.end()) return k;
  const auto a = f->second.find(k);
  return a == f->second.end() ? k : a->second;
}

std::vector<std::string> Distinct(const std::vector<PaperEntry>& entries, std::string PaperEntry::*field) {
  std::vector<std::string> out;
  for (const auto& e : entries)
    if (std::find(out.begin(), out.end(), e.*field) == out.end()) out.push_back(e.*field);
  return out;
}

std::string Quoted(const std::vector<std::string>& v) {
  std::vector<std::string> q;
  for (const auto& s : v) q.push_back("'" + s + "'");
  return Join(q, ", ");
}

}  // namespace

std::string NormalizeKey(std::string_view s) {
  std::string out;
  for (unsigned char c : s)
    if (std::isalnum(c) || c == '@') out += static_cast<char>(std::tolower(c));
  return out;
}

std::string PaperEntry::Describe() const {
  std::string s = fmt::format("method '{}', dataset '{}'", method, dataset);
  if (!setting.empty()) s += fmt::format(", setting '{}'", setting);
  return s + fmt::format(", metric '{}'", metric);
}

PaperReference LoadPaperReference(const fs::path& path) {
  YAML::Node root;
  try {
    root = YAML::Load(ReadFile(path));
  } catch (const YAML::Exception& e) {
    ThrowInput("paper reference {}:{}: YAML syntax error: {}", path.string(), e.mark.line + 1, e.msg);
  }
  if (!root.IsMap()) ThrowInput("paper reference {}: expected a mapping at the top level", path.string());
  PaperReference ref;
  ref.path = path;
  ref.schema = Required(root, "schema", path, 1);
  if (ref.schema != kSchema)
    ThrowInput("paper reference {}: schema '{}', expected '{}'", path.string(), ref.schema, kSchema);
  ref.id = Required(root, "id", path, 1);
  if (ref.id.empty()) ThrowInput("paper reference {}: 'id' is empty", path.string());
  ref.number = static_cast<int>(ParseInt(Required(root, "number", path, 1), path.string() + ": number"));
  ref.supplementary = root["supplementary"] && root["supplementary"].as<bool>();
  ref.caption = Optional(root, "caption", path);
  ref.latex_label = Optional(root, "latex_label", path);
  ref.source = Optional(root, "source", path);
  ref.layout = Optional(root, "layout", path);
  if (const YAML::Node notes = root["notes"]) {
    if (!notes.IsSequence()) ThrowInput("{}:{}: 'notes' must be a list of strings", path.string(), Line(notes));
    for (const auto& n : notes) ref.notes.push_back(Scalar(n, path, "notes[]"));
  }
  if (const YAML::Node aliases = root["aliases"]) {
    if (!aliases.IsMap()) ThrowInput("{}:{}: 'aliases' must map a field to {{alias: name}}", path.string(), Line(aliases));
    for (const auto& f : aliases) {
      const std::string field = f.first.as<std::string>();
      if (!kAliasFields.count(field))
        ThrowInput("{}:{}: aliases for unknown field '{}' (expected method, dataset, setting or metric)", path.string(),
                   Line(f.first), field);
      if (!f.second.IsMap()) ThrowInput("{}:{}: aliases.{} must be a mapping", path.string(), Line(f.second), field);
      for (const auto& a : f.second)
        ref.aliases[field][NormalizeKey(a.first.as<std::string>())] = NormalizeKey(Scalar(a.second, path, "alias"));
    }
  }
  const YAML::Node metrics = root["metrics"];
  if (!metrics || !metrics.IsMap() || metrics.size() == 0)
    ThrowInput("paper reference {}: 'metrics' must be a non-empty mapping name -> {{unit, header}}", path.string());
  for (const auto& m : metrics) {
    PaperMetric pm;
    pm.name = m.first.as<std::string>();
    if (!m.second.IsMap()) ThrowInput("{}:{}: metric '{}' must be a mapping {{unit, header}}", path.string(), Line(m.second), pm.name);
    pm.unit = Required(m.second, "unit", path, Line(m.second));
    pm.header = Optional(m.second, "header", path);
    if (!kUnits.count(pm.unit))
      ThrowInput("{}:{}: metric '{}' has unit '{}', expected one of percent, count, ratio, GiB, ms, s, text", path.string(),
                 Line(m.second), pm.name, pm.unit);
    ref.metrics.push_back(pm);
  }
  const YAML::Node entries = root["entries"];
  if (!entries || !entries.IsSequence() || entries.size() == 0)
    ThrowInput("paper reference {}: 'entries' must be a non-empty list", path.string());
  std::map<std::string, int> seen;
  for (const auto& e : entries) {
    const int line = Line(e);
    if (!e.IsMap()) ThrowInput("{}:{}: an entry must be a mapping", path.string(), line);
    for (const auto& kv : e) {
      const std::string k = kv.first.as<std::string>();
      if (!kEntryKeys.count(k))
        ThrowInput("{}:{}: unknown entry key '{}' (expected {})", path.string(), line, k,
                   Join(std::vector<std::string>(kEntryKeys.begin(), kEntryKeys.end()), ", "));
    }
    PaperEntry pe;
    pe.line = line;
    pe.method = Required(e, "method", path, line);
    pe.dataset = Required(e, "dataset", path, line);
    pe.setting = Optional(e, "setting", path);
    pe.metric = Required(e, "metric", path, line);
    pe.mark = Optional(e, "mark", path);
    pe.text = Optional(e, "text", path);
    const PaperMetric* metric = ref.Metric(pe.metric);
    if (!metric)
      ThrowInput("{}:{}: entry uses metric '{}', which 'metrics' does not declare", path.string(), line, pe.metric);
    if (!pe.mark.empty() && !kMarks.count(pe.mark))
      ThrowInput("{}:{}: mark '{}' is not one of bold, underline, italic, bold+underline, bold+italic", path.string(), line, pe.mark);
    const YAML::Node v = e["value"];
    if (metric->unit == "text") {
      if (v && !v.IsNull()) ThrowInput("{}:{}: text metric '{}' takes 'text', not 'value'", path.string(), line, pe.metric);
      pe.printed = e["printed"] ? Optional(e, "printed", path) : pe.text;
    } else {
      if (!v) ThrowInput("{}:{}: entry ({}) has no 'value'", path.string(), line, pe.Describe());
      if (!pe.text.empty()) ThrowInput("{}:{}: numeric metric '{}' takes 'value', not 'text'", path.string(), line, pe.metric);
      if (!v.IsNull()) pe.value = ParseDouble(Scalar(v, path, "value"), fmt::format("{}:{}: value", path.string(), line));
      pe.printed = e["printed"] ? Optional(e, "printed", path) : (v.IsNull() ? "-" : v.Scalar());
    }
    const std::string key = NormalizeKey(pe.method) + "|" + NormalizeKey(pe.dataset) + "|" + NormalizeKey(pe.setting) +
                            "|" + NormalizeKey(pe.metric);
    if (const auto it = seen.find(key); it != seen.end())
      ThrowInput("{}:{}: entry ({}) repeats the entry of line {}", path.string(), line, pe.Describe(), it->second);
    seen[key] = line;
    ref.entries.push_back(std::move(pe));
  }
  return ref;
}

std::vector<PaperReference> LoadPaperReferences(const fs::path& dir) {
  if (!IsDirectory(dir)) ThrowInput("paper references: {} is not a folder", dir.string());
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".yaml") names.push_back(e.path().filename().string());
  NaturalSort(names);
  std::vector<PaperReference> out;
  for (const auto& n : names) out.push_back(LoadPaperReference(dir / n));
  return out;
}

const PaperMetric* PaperReference::Metric(std::string_view name) const {
  for (const auto& m : metrics)
    if (m.name == name) return &m;
  const std::string k = AliasKey(*this, "metric", name);
  for (const auto& m : metrics)
    if (NormalizeKey(m.name) == k) return &m;
  return nullptr;
}

const PaperEntry* PaperReference::Find(std::string_view method, std::string_view dataset, std::string_view metric,
                                       std::string_view setting) const {
  const std::string m = AliasKey(*this, "method", method), d = AliasKey(*this, "dataset", dataset),
                    s = AliasKey(*this, "setting", setting), k = AliasKey(*this, "metric", metric);
  for (const auto& e : entries)
    if (NormalizeKey(e.method) == m && NormalizeKey(e.dataset) == d && NormalizeKey(e.setting) == s &&
        NormalizeKey(e.metric) == k)
      return &e;
  return nullptr;
}

const PaperEntry& PaperReference::Get(std::string_view method, std::string_view dataset, std::string_view metric,
                                      std::string_view setting) const {
  if (const PaperEntry* e = Find(method, dataset, metric, setting)) return *e;
  std::vector<std::string> metric_names;
  for (const auto& m : metrics) metric_names.push_back(m.name);
  ThrowInput("paper reference {} ({}): no entry for method '{}', dataset '{}', setting '{}', metric '{}'; the file has "
             "methods {}; datasets {}; settings {}; metrics {}",
             path.string(), id, method, dataset, setting, metric, Quoted(Methods()), Quoted(Datasets()),
             Quoted(Settings()), Quoted(metric_names));
}

double PaperReference::Value(std::string_view method, std::string_view dataset, std::string_view metric,
                             std::string_view setting) const {
  const PaperEntry& e = Get(method, dataset, metric, setting);
  if (!e.value)
    ThrowInput("paper reference {}:{}: entry ({}) is printed as '{}', not a number", path.string(), e.line, e.Describe(),
               e.printed);
  return *e.value;
}

std::vector<std::string> PaperReference::Methods() const { return Distinct(entries, &PaperEntry::method); }
std::vector<std::string> PaperReference::Datasets() const { return Distinct(entries, &PaperEntry::dataset); }
std::vector<std::string> PaperReference::Settings() const { return Distinct(entries, &PaperEntry::setting); }

double PaperToCanonical(const PaperMetric& metric, double value) {
  if (metric.unit == "percent") return value / 100.0;
  if (metric.unit == "GiB") return value * 1073741824.0;
  if (metric.unit == "ms") return value / 1000.0;
  return value;
}

bool UnitMatches(const PaperMetric& metric, const NumberFormat& f) {
  using K = NumberFormat::Kind;
  if (metric.unit == "percent") return f.kind == K::kPercent;
  if (metric.unit == "GiB") return f.kind == K::kBytes;
  if (metric.unit == "ms" || metric.unit == "s") return f.kind == K::kDuration;
  if (metric.unit == "count" || metric.unit == "ratio") return f.kind == K::kInteger || f.kind == K::kNumber;
  return false;
}

ResultTable PaperTable(const PaperReference& ref) {
  ResultTable t;
  t.caption = fmt::format("{} {} (paper, as printed): {}", ref.supplementary ? "Supplementary table" : "Table",
                          ref.number, ref.caption);
  std::vector<std::string> datasets = ref.Datasets();
  const std::vector<std::string> methods = ref.Methods();
  auto column = [&](const std::string& metric, const std::string& group) {
    Column c;
    c.header = metric;
    c.group = group;
    c.format = NumberFormat::Text();
    c.align = ref.Metric(metric)->unit == "text" ? Align::kLeft : Align::kRight;
    return c;
  };
  auto cell = [](const PaperEntry* e) { return e ? Cell::Text(e->printed) : Cell{}; };

  if (methods.size() == 1 && methods[0].empty()) {
    // Table 1 has no methods: one row per dataset, one column per metric.
    t.row_header = "Dataset";
    for (const auto& m : ref.metrics) t.columns.push_back(column(m.name, ""));
    for (const auto& d : datasets) {
      Row r;
      r.label = d;
      for (const auto& m : ref.metrics) r.cells.push_back(cell(ref.Find("", d, m.name)));
      t.rows.push_back(std::move(r));
    }
    return t;
  }
  // Columns: datasets in order of appearance ("" first: dataset-independent columns), then the metrics each
  // dataset has, in the order 'metrics' declares them. Rows: (method, setting) in order of appearance.
  t.row_header = "Method";
  std::stable_partition(datasets.begin(), datasets.end(), [](const std::string& d) { return d.empty(); });
  std::vector<std::pair<std::string, std::string>> cols;  // (dataset, metric)
  for (const auto& d : datasets)
    for (const auto& m : ref.metrics)
      for (const auto& e : ref.entries)
        if (e.dataset == d && e.metric == m.name) {
          cols.emplace_back(d, m.name);
          break;
        }
  for (const auto& [d, m] : cols) t.columns.push_back(column(m, d));
  std::vector<std::pair<std::string, std::string>> rows;  // (method, setting)
  for (const auto& e : ref.entries)
    if (std::find(rows.begin(), rows.end(), std::make_pair(e.method, e.setting)) == rows.end())
      rows.emplace_back(e.method, e.setting);
  for (const auto& [m, s] : rows) {
    Row r;
    r.label = s.empty() ? m : m + " [" + s + "]";
    for (const auto& [d, metric] : cols) {
      const PaperEntry* e = nullptr;
      for (const auto& x : ref.entries)
        if (x.method == m && x.setting == s && x.dataset == d && x.metric == metric) e = &x;
      r.cells.push_back(cell(e));
    }
    t.rows.push_back(std::move(r));
  }
  return t;
}

}  // namespace vpr::report
