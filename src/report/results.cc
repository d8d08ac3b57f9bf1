#include "report/results.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <regex>
#include <set>

#include "util/error.h"
#include "util/log.h"
#include "util/natsort.h"
#include "util/strings.h"

namespace vpr::report {

// ---- loading ----

std::string LoadedResult::Where() const { return path.empty() ? (name.empty() ? "result" : name) : path.string(); }

void ValidateResult(const Json& j, std::string_view where) {
  if (!j.is_object()) ThrowInput("{}: a result must be a JSON object, found {}", where, j.type_name());
  const auto need_string = [&](std::string_view path) {
    const Json* v = FindPath(j, path);
    if (!v) ThrowInput("{}: missing field '{}' (not a vprbench run result?)", where, path);
    if (!v->is_string()) ThrowInput("{}: field '{}' must be a string, found {}", where, path, v->type_name());
  };
  need_string("config");
  need_string("dataset.name");
  const Json* recall = FindPath(j, "recall");
  if (!recall) ThrowInput("{}: missing field 'recall' (not a vprbench run result?)", where);
  if (!recall->is_object()) ThrowInput("{}: field 'recall' must be an object K -> fraction, found {}", where, recall->type_name());
  for (const auto& [k, v] : recall->items()) {
    if (!v.is_number()) ThrowInput("{}: recall.{} must be a number, found {}", where, k, v.type_name());
    const double x = v.get<double>();
    if (!(x >= 0.0 && x <= 1.0)) ThrowInput("{}: recall.{} = {} is not a fraction in [0, 1]", where, k, x);
  }
  if (const Json* label = FindPath(j, "label"); label && !label->is_string() && !label->is_null())
    ThrowInput("{}: field 'label' must be a string, found {}", where, label->type_name());
}

LoadedResult LoadResult(const fs::path& path) {
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::exception& e) {
    ThrowInput("result {}: cannot read: {}", path.string(), e.what());
  }
  LoadedResult r;
  r.path = path;
  try {
    r.json = Json::parse(text);
  } catch (const Json::parse_error& e) {
    ThrowInput("result {}: malformed JSON at byte {}: {}", path.string(), e.byte, e.what());
  }
  ValidateResult(r.json, path.string());
  return r;
}

std::vector<LoadedResult> LoadResults(const std::vector<fs::path>& paths) {
  std::vector<LoadedResult> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> names;
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file() && e.path().extension() == ".json") names.push_back(e.path().filename().string());
      NaturalSort(names);
      size_t taken = 0;
      for (const auto& n : names) {
        const fs::path f = p / n;
        Json j;
        try {
          j = Json::parse(ReadFile(f));
        } catch (const Json::parse_error& e) {
          ThrowInput("result {}: malformed JSON at byte {}: {}", f.string(), e.byte, e.what());
        }
        // Other JSON files may live beside results (manifests, artefact metadata): only results count.
        if (!j.is_object() || !j.contains("config") || !j.contains("recall")) {
          LogInfo("report: skipping {} (no 'config' and 'recall': not a run result)", f.string());
          continue;
        }
        ValidateResult(j, f.string());
        out.push_back({f, std::move(j), ""});
        ++taken;
      }
      if (taken == 0) ThrowInput("results folder {}: no result JSON files in it", p.string());
    } else if (fs::exists(p, ec)) {
      out.push_back(LoadResult(p));
    } else {
      ThrowInput("result {}: no such file or folder", p.string());
    }
  }
  return out;
}

// ---- fields ----

const Json* FindPath(const Json& j, std::string_view dotted) {
  const Json* cur = &j;
  for (const std::string& part : Split(dotted, '.')) {
    if (cur->is_object()) {
      const auto it = cur->find(part);
      if (it == cur->end()) return nullptr;
      cur = &*it;
    } else if (cur->is_array()) {
      if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos) return nullptr;
      const size_t i = std::stoul(part);
      if (i >= cur->size()) return nullptr;
      cur = &(*cur)[i];
    } else {
      return nullptr;
    }
  }
  return cur;
}

std::string ValueText(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_unsigned()) return std::to_string(v.get<uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<int64_t>());
  if (v.is_number_float()) return fmt::format("{}", v.get<double>());
  if (v.is_null()) return "";
  return v.dump();
}

namespace {

std::string LastComponent(std::string_view path) {
  const size_t dot = path.rfind('.');
  return std::string(dot == std::string_view::npos ? path : path.substr(dot + 1));
}

std::string CanonicalField(std::string_view field) {
  if (field == "dataset") return "dataset.name";
  return std::string(field);
}

// A column source resolved against the results: where the value is and how it prints.
struct Source {
  ColumnSpec spec;
  std::string path;          // JSON path of the value
  double input_scale = 1.0;  // JSON value * input_scale = canonical unit (ms fields -> seconds)
  NumberFormat format;
  std::string header, metric;
  Better better = Better::kNone;
};

std::string WithUnit(const std::string& base, const NumberFormat& f) {
  const std::string u = f.UnitLabel();
  if (u.empty() || f.kind == NumberFormat::Kind::kPercent) return base;
  return base + " (" + u + ")";
}

Source Resolve(const ColumnSpec& spec, const std::vector<LoadedResult>& results) {
  Source s;
  s.spec = spec;
  const std::string src = Trim(spec.source);
  const std::string lower = ToLower(src);
  std::smatch m;
  static const std::regex kRecall(R"(^r@(\d+)$)");
  static const std::regex kMap(R"(^map(?:[-.@_](\w+))?$)");
  std::string base;
  if (std::regex_match(lower, m, kRecall)) {
    s.path = "recall." + m[1].str();
    s.format = NumberFormat::Percent(1);
    base = s.metric = "R@" + m[1].str();
    s.better = Better::kHigher;
  } else if (std::regex_match(lower, m, kMap)) {
    s.path = m[1].matched ? "map." + m[1].str() : "map";
    s.format = NumberFormat::Percent(1);
    base = s.metric = m[1].matched ? "mAP-" + m[1].str() : "mAP";
    if (m[1].matched) base = "mAP " + m[1].str();
    s.better = Better::kHigher;
  } else if (lower == "storage" || lower == "storage_bytes") {
    s.path = "storage_bytes";
    s.format = NumberFormat::Bytes("auto", 2);
    base = "Storage";
    s.metric = "Storage";
    s.better = Better::kLower;
  } else if (lower == "time" || lower == "ms_per_query" || lower == "retrieval_ms_per_query") {
    s.path = "retrieval_ms_per_query";
    s.input_scale = 1e-3;
    s.format = NumberFormat::Duration("ms", 2);
    base = "Time";
    s.metric = "Time";
    s.better = Better::kLower;
  } else if (lower == "total_time") {
    s.path = "time_s.total";
    s.format = NumberFormat::Duration("ms", 0);
    base = "Total time";
    s.metric = "TotalTime";
    s.better = Better::kLower;
  } else if (lower == "db_segments" || lower == "n_db" || lower == "segments.database") {
    s.path = "segments.database";
    s.format = NumberFormat::Integer();
    base = s.metric = "N_db";
  } else if (lower == "query_segments" || lower == "segments.query") {
    s.path = "segments.query";
    s.format = NumberFormat::Integer();
    base = "N_q";
    s.metric = "N_q";
  } else if (lower == "dim" || lower == "descriptor_dim") {
    s.path = "descriptor_dim";
    s.format = NumberFormat::Integer();
    base = s.metric = "Dim";
  } else if (lower == "db_images" || lower == "query_images") {
    s.path = "dataset." + lower;
    s.format = NumberFormat::Integer();
    base = s.metric = lower;
  } else {
    // A dotted path: the format follows the field's name and its JSON type in the first result that has it.
    s.path = src;
    base = s.metric = src;
    const std::string last = LastComponent(src);
    if (StartsWith(src, "time_s.")) {
      s.format = NumberFormat::Duration("ms", 1);
      s.better = Better::kLower;
    } else if (EndsWith(last, "_ms") || last.find("_ms_") != std::string::npos) {
      s.input_scale = 1e-3;
      s.format = NumberFormat::Duration("ms", 2);
      s.better = Better::kLower;
    } else if (EndsWith(last, "bytes")) {
      s.format = NumberFormat::Bytes("auto", 2);
      s.better = Better::kLower;
    } else {
      s.format = NumberFormat::Number(3);
      for (const auto& r : results) {
        const Json* v = FindPath(r.json, src);
        if (!v || v->is_null()) continue;
        if (v->is_number_integer() || v->is_number_unsigned()) s.format = NumberFormat::Integer();
        else if (!v->is_number()) s.format = NumberFormat::Text();
        break;
      }
    }
  }
  if (spec.format) s.format = *spec.format;
  if (!spec.metric.empty()) s.metric = spec.metric;
  s.header = spec.header.empty() ? WithUnit(base, s.format) : spec.header;
  return s;
}

// The cell of one result for one source (value absent when the field is).
Cell CellOf(const LoadedResult& r, const Source& s) {
  Cell c;
  const Json* v = FindPath(r.json, s.path);
  if (!v || v->is_null()) return c;
  if (s.format.kind == NumberFormat::Kind::kText || !v->is_number()) {
    if (s.format.kind != NumberFormat::Kind::kText)
      ThrowInput("{}: column '{}' (format {}) needs a number at '{}', found {} {}", r.Where(), s.spec.source,
                 s.format.Name(), s.path, v->type_name(), v->dump());
    c.text = ValueText(*v);
    return c;
  }
  c.value = v->get<double>() * s.input_scale;
  return c;
}

bool PlainNumber(const std::string& s) {
  static const std::regex kPlain(R"(^-?\d+(\.\d+)?$)");
  return std::regex_match(s, kPlain);
}

std::string Alias(const std::map<std::string, std::string>& aliases, const std::string& key) {
  if (const auto it = aliases.find(key); it != aliases.end()) return it->second;
  const std::string n = NormalizeKey(key);
  for (const auto& [k, v] : aliases)
    if (NormalizeKey(k) == n) return v;
  return key;
}

struct KeyContext {
  const LoadedResult* result;
  std::string row, group, section;
};

std::string KeyFrom(const std::string& expr, const KeyContext& ctx, bool setting) {
  if (expr == "row") return ctx.row;
  if (expr == "group") return ctx.group;
  if (expr == "section") return ctx.section;
  if (!expr.empty() && expr[0] == '=') return expr.substr(1);
  const std::string field = CanonicalField(expr);
  const Json* v = FindPath(ctx.result->json, field);
  if (!v || v->is_null()) return "";
  return setting ? LastComponent(field) + "=" + ValueText(*v) : ValueText(*v);
}

}  // namespace

// ---- specs ----

ColumnSpec ColumnSpec::Parse(std::string_view text) {
  ColumnSpec c;
  std::string s = Trim(text);
  if (const size_t eq = s.find('='); eq != std::string::npos) {
    c.header = Trim(s.substr(eq + 1));
    s = Trim(s.substr(0, eq));
  }
  if (const size_t colon = s.rfind(':'); colon != std::string::npos) {
    c.format = NumberFormat::Parse(s.substr(colon + 1));
    s = Trim(s.substr(0, colon));
  }
  if (s.empty()) ThrowConfig("report column '{}': empty source (expected e.g. R@1, storage:GiB, time_s.total:ms)", text);
  c.source = s;
  return c;
}

std::vector<ColumnSpec> ColumnSpec::ParseList(std::string_view list) {
  std::vector<ColumnSpec> out;
  for (const auto& part : Split(list, ','))
    if (!Trim(part).empty()) out.push_back(Parse(part));
  if (out.empty()) ThrowConfig("report --columns '{}': no columns", list);
  return out;
}

void TableSpec::Check() const {
  if (Trim(rows).empty()) ThrowConfig("report: the row field is empty (expected label, dataset or a dotted path)");
  for (const auto& c : columns)
    if (c.format) c.format->Check();
}

std::vector<std::string> ResultLabels(const std::vector<LoadedResult>& results) {
  std::vector<std::string> labels(results.size());
  std::vector<size_t> unlabelled;
  for (size_t i = 0; i < results.size(); ++i) {
    const Json* l = FindPath(results[i].json, "label");
    if (l && l->is_string() && !l->get<std::string>().empty()) labels[i] = l->get<std::string>();
    else unlabelled.push_back(i);
  }
  // Unlabelled results are named by the '|' parts of their canonical config strings that differ among them.
  std::vector<std::vector<std::string>> parts;
  for (size_t i : unlabelled) parts.push_back(Split(FindPath(results[i].json, "config")->get<std::string>(), '|'));
  const bool aligned = !parts.empty() && std::all_of(parts.begin(), parts.end(), [&](const auto& p) {
    return p.size() == parts[0].size();
  });
  std::vector<size_t> differing;
  if (aligned)
    for (size_t k = 0; k < parts[0].size(); ++k)
      for (const auto& p : parts)
        if (p[k] != parts[0][k]) {
          differing.push_back(k);
          break;
        }
  for (size_t u = 0; u < unlabelled.size(); ++u) {
    std::vector<std::string> pick;
    for (size_t k : differing) pick.push_back(parts[u][k]);
    labels[unlabelled[u]] = pick.empty() ? Join(parts[u], "|") : Join(pick, "|");
  }
  return labels;
}

std::string FieldText(const LoadedResult& r, std::string_view field, const std::string& auto_label) {
  if (field == "label") return auto_label;
  const std::string f = CanonicalField(field);
  const Json* v = FindPath(r.json, f);
  if (!v || v->is_null())
    ThrowInput("{}: no field '{}' (used as a row, section, group or series key)", r.Where(), f);
  return ValueText(*v);
}

ResultTable FromResults(const std::vector<Json>& results, const TableSpec& spec) {
  std::vector<LoadedResult> loaded;
  for (size_t i = 0; i < results.size(); ++i) loaded.push_back({fs::path(), results[i], fmt::format("result #{}", i)});
  return FromResults(loaded, spec);
}

ResultTable FromResults(const std::vector<LoadedResult>& results, const TableSpec& spec) {
  spec.Check();
  if (results.empty()) ThrowConfig("report: no results to tabulate");
  for (const auto& r : results) ValidateResult(r.json, r.Where());
  const std::vector<std::string> labels = ResultLabels(results);

  std::vector<ColumnSpec> specs = spec.columns;
  if (specs.empty())
    for (const auto& [k, v] : results[0].json.at("recall").items()) specs.push_back(ColumnSpec::Parse("R@" + k));
  std::vector<Source> sources;
  for (const auto& c : specs) sources.push_back(Resolve(c, results));

  const size_t n = results.size();
  std::vector<std::string> row_key(n), group_key(n), section_key(n);
  std::vector<std::string> rows, groups, sections;
  auto add_unique = [](std::vector<std::string>& v, const std::string& s) {
    if (std::find(v.begin(), v.end(), s) == v.end()) v.push_back(s);
  };
  for (size_t i = 0; i < n; ++i) {
    row_key[i] = FieldText(results[i], spec.rows, labels[i]);
    if (!spec.column_group.empty()) group_key[i] = FieldText(results[i], spec.column_group, labels[i]);
    if (!spec.sections.empty()) section_key[i] = FieldText(results[i], spec.sections, labels[i]);
    add_unique(rows, row_key[i]);
    add_unique(groups, group_key[i]);
    add_unique(sections, section_key[i]);
  }
  if (spec.sort_rows) NaturalSort(rows);
  // A row's section is that of its first result; sections keep their order of first appearance.
  std::map<std::string, std::string> row_section;
  for (size_t i = 0; i < n; ++i) row_section.emplace(row_key[i], section_key[i]);
  std::stable_sort(rows.begin(), rows.end(), [&](const std::string& a, const std::string& b) {
    const auto ia = std::find(sections.begin(), sections.end(), row_section[a]);
    const auto ib = std::find(sections.begin(), sections.end(), row_section[b]);
    return ia < ib;
  });

  ResultTable t;
  t.caption = spec.caption;
  t.label = spec.label;
  if (!spec.row_header.empty()) t.row_header = spec.row_header;
  else if (spec.rows == "label") t.row_header = "Method";
  else if (spec.rows == "dataset" || spec.rows == "dataset.name") t.row_header = "Dataset";
  else t.row_header = LastComponent(spec.rows);
  for (const auto& g : groups)
    for (const auto& s : sources) {
      Column c;
      c.header = s.header;
      c.group = g;
      c.format = s.format;
      c.better = s.better;
      c.align = s.format.kind == NumberFormat::Kind::kText ? Align::kLeft : Align::kRight;
      t.columns.push_back(c);
    }
  // Which result fills each (row, group).
  std::map<std::pair<size_t, size_t>, size_t> owner;
  for (size_t i = 0; i < n; ++i) {
    const size_t r = std::find(rows.begin(), rows.end(), row_key[i]) - rows.begin();
    const size_t g = std::find(groups.begin(), groups.end(), group_key[i]) - groups.begin();
    const auto [it, fresh] = owner.emplace(std::make_pair(r, g), i);
    if (!fresh)
      ThrowConfig("report: {} and {} both give the cells of row '{}'{} (rows from '{}'{}); choose a row field or column "
                  "group that tells them apart, or give the results distinct labels",
                  results[it->second].Where(), results[i].Where(), row_key[i],
                  spec.column_group.empty() ? "" : fmt::format(", group '{}'", group_key[i]), spec.rows,
                  spec.column_group.empty() ? "" : fmt::format(", groups from '{}'", spec.column_group));
  }
  std::vector<bool> source_seen(sources.size(), false);
  std::set<std::string> warned;
  const ReferenceSpec& rs = spec.reference;
  const bool group_is_dataset = CanonicalField(spec.column_group) == "dataset.name";
  for (size_t r = 0; r < rows.size(); ++r) {
    Row row;
    row.label = rows[r];
    row.section = row_section[rows[r]];
    for (size_t g = 0; g < groups.size(); ++g) {
      const auto it = owner.find({r, g});
      for (size_t s = 0; s < sources.size(); ++s) {
        if (it == owner.end()) {
          row.cells.emplace_back();
          continue;
        }
        const LoadedResult& res = results[it->second];
        Cell cell = CellOf(res, sources[s]);
        if (cell.value || !cell.text.empty()) source_seen[s] = true;
        if (rs.paper) {
          const KeyContext ctx{&res, rows[r], groups[g], row.section};
          std::string method = KeyFrom(rs.method.empty() ? "row" : rs.method, ctx, false);
          std::string dataset = KeyFrom(rs.dataset.empty() ? (group_is_dataset ? "group" : "dataset.name") : rs.dataset, ctx, false);
          std::string setting = rs.setting.empty() ? "" : KeyFrom(rs.setting, ctx, true);
          bool applicable = true;
          if (const Json* p = FindPath(res.json, "paper"); p && p->is_object()) {
            if (const Json* tab = FindPath(*p, "table"); tab && tab->is_string())
              applicable = NormalizeKey(tab->get<std::string>()) == NormalizeKey(rs.paper->id) ||
                           NormalizeKey(tab->get<std::string>()) == NormalizeKey(rs.paper->path.stem().string());
            if (const Json* v = FindPath(*p, "method"); v && v->is_string()) method = v->get<std::string>();
            if (const Json* v = FindPath(*p, "dataset"); v && v->is_string()) dataset = v->get<std::string>();
            if (const Json* v = FindPath(*p, "setting"); v && v->is_string()) setting = v->get<std::string>();
          }
          method = Alias(rs.aliases, method);
          dataset = Alias(rs.aliases, dataset);
          setting = Alias(rs.aliases, setting);
          const PaperEntry* e = applicable ? rs.paper->Find(method, dataset, sources[s].metric, setting) : nullptr;
          const PaperMetric* pm = e ? rs.paper->Metric(e->metric) : nullptr;
          if (applicable && !e) {
            const std::string w = fmt::format(
                "reference {}: no paper value for method '{}', dataset '{}'{}, metric '{}' (paper methods: {}; datasets: {})",
                rs.paper->id, method, dataset, setting.empty() ? "" : fmt::format(", setting '{}'", setting),
                sources[s].metric, Join(rs.paper->Methods(), ", "), Join(rs.paper->Datasets(), ", "));
            if (warned.insert(w).second) t.warnings.push_back(w);
          } else if (e && !UnitMatches(*pm, sources[s].format)) {
            const std::string w = fmt::format("reference {}: metric '{}' is in {}, column '{}' prints {}; not compared",
                                              rs.paper->id, pm->name, pm->unit, sources[s].header, sources[s].format.Name());
            if (warned.insert(w).second) t.warnings.push_back(w);
          } else if (e && e->value) {
            cell.reference = PaperToCanonical(*pm, *e->value);
            if (!PlainNumber(e->printed)) cell.reference_text = e->printed;
          }
        }
        row.cells.push_back(std::move(cell));
      }
    }
    t.rows.push_back(std::move(row));
  }
  for (size_t s = 0; s < sources.size(); ++s) {
    if (source_seen[s]) continue;
    const std::string parent = sources[s].path.find('.') == std::string::npos
                                   ? std::string()
                                   : sources[s].path.substr(0, sources[s].path.rfind('.'));
    const Json* p = parent.empty() ? &results[0].json : FindPath(results[0].json, parent);
    std::vector<std::string> keys;
    if (p && p->is_object())
      for (const auto& [k, v] : p->items()) keys.push_back(k);
    ThrowConfig("report column '{}': no result has a value at '{}' (e.g. {}{}{})", sources[s].spec.source, sources[s].path,
                results[0].Where(), keys.empty() ? "" : fmt::format(" has {}: ", parent.empty() ? "top-level fields" : "'" + parent + "' keys"),
                Join(keys, ", "));
  }
  return t;
}

}  // namespace vpr::report
