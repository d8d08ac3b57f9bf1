#include "datasets/positives.h"

#include <algorithm>

#include "datasets/image_lists.h"
#include "io/npy.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

std::vector<int64_t> Resolve(const std::vector<ImageRef>& refs, const NameIndex& names, size_t n, int64_t base,
                             std::string_view what, const char* side) {
  std::vector<int64_t> out;
  out.reserve(refs.size());
  for (const auto& r : refs) {
    if (r.is_name) {
      const int64_t i = names.Find(r.name);
      if (i < 0) ThrowInput("{}: '{}' is not a {} image of the dataset", what, r.name, side);
      out.push_back(i);
    } else {
      const int64_t i = r.index - base;
      if (i < 0 || i >= static_cast<int64_t>(n))
        ThrowInput("{}: {} index {} is outside [{}, {}) ({} {} images, indices count from {})", what, side, r.index,
                   base, static_cast<int64_t>(n) + base, n, side, base);
      out.push_back(i);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool IsPairRow(const py::Value& row) {
  if (!IsSequenceValue(row)) return false;
  std::vector<py::ValuePtr> items;
  if (row.kind == py::Kind::kNdArray) {
    if (!row.array.is_object() || row.array.shape.size() != 1) return false;
    items = row.array.objects;
  } else {
    items = row.items;
  }
  return items.size() == 2 && ScalarRef(*items[0]).has_value() &&
         (IsSequenceValue(*items[1]) || items[1]->kind == py::Kind::kNone);
}

std::vector<py::ValuePtr> RowItems(const py::Value& row, std::string_view what) {
  if (row.kind == py::Kind::kNdArray && row.array.is_object()) return row.array.objects;
  if (row.kind == py::Kind::kList || row.kind == py::Kind::kTuple) return row.items;
  ThrowInput("{}: expected a [query, positives] row, found a {}", what, py::KindName(row.kind));
}

}  // namespace

NameIndex::NameIndex(const std::vector<std::string>& keys) {
  std::unordered_map<std::string, int> stem_count;
  for (const auto& k : keys) ++stem_count[Stem(k)];
  for (size_t i = 0; i < keys.size(); ++i) {
    by_key_.emplace(keys[i], static_cast<int64_t>(i));
    const std::string s = Stem(keys[i]);
    if (stem_count[s] == 1) by_stem_.emplace(s, static_cast<int64_t>(i));
  }
}

int64_t NameIndex::Find(std::string_view name) const {
  const std::string key = ImageKey(name);
  if (auto it = by_key_.find(key); it != by_key_.end()) return it->second;
  if (auto it = by_stem_.find(key); it != by_stem_.end()) return it->second;
  if (auto it = by_stem_.find(Stem(key)); it != by_stem_.end()) return it->second;
  return -1;
}

PositivesLayout ParsePositivesLayout(const std::string& s) {
  if (s == "auto") return PositivesLayout::kAuto;
  if (s == "per-query") return PositivesLayout::kPerQuery;
  if (s == "pairs") return PositivesLayout::kPairs;
  if (s == "row-second") return PositivesLayout::kRowSecond;
  ThrowConfig("positives layout '{}' is unknown (expected auto, per-query, pairs or row-second)", s);
}

std::vector<std::vector<int64_t>> PositivesFromValue(const py::Value& v, PositivesLayout layout, int64_t base,
                                                     const Dataset& ds, std::string_view what) {
  const size_t nq = ds.q_images.size(), ndb = ds.db_images.size();
  const NameIndex db_names(ds.db_images), q_names(ds.q_images);
  std::vector<std::vector<int64_t>> out(nq);
  auto query_index = [&](const ImageRef& r, std::string_view w) {
    return Resolve({r}, q_names, nq, base, w, "query")[0];
  };
  if (v.kind == py::Kind::kDict) {
    // {query: positives}: queries not in the dict have no positives.
    for (const auto& [k, val] : v.dict) {
      auto kr = ScalarRef(*k);
      if (!kr) ThrowInput("{}: dict keys must be query indices or names, found a {}", what, py::KindName(k->kind));
      const std::string w = fmt::format("{}[{}]", what, kr->is_name ? kr->name : std::to_string(kr->index));
      const int64_t q = query_index(*kr, w);
      auto pos = Resolve(RefsOf(*val, w), db_names, ndb, base, w, "database");
      out[q].insert(out[q].end(), pos.begin(), pos.end());
    }
  } else {
    const std::vector<py::ValuePtr> rows = TopRows(v, what);
    if (layout == PositivesLayout::kAuto)
      layout = !rows.empty() && std::all_of(rows.begin(), rows.end(), [](const auto& r) { return IsPairRow(*r); })
                   ? PositivesLayout::kPairs
                   : PositivesLayout::kPerQuery;
    if (layout != PositivesLayout::kPairs && rows.size() != nq)
      ThrowInput("{}: {} rows for {} queries (one row per query in natural order expected)", what, rows.size(), nq);
    for (size_t i = 0; i < rows.size(); ++i) {
      const std::string w = fmt::format("{}[{}]", what, i);
      if (layout == PositivesLayout::kPerQuery) {
        out[i] = Resolve(RefsOf(*rows[i], w), db_names, ndb, base, w, "database");
        continue;
      }
      const auto items = RowItems(*rows[i], w);
      if (items.size() < 2) ThrowInput("{}: expected a [query, positives] row, found {} items", w, items.size());
      auto pos = Resolve(RefsOf(*items[1], w + "[1]"), db_names, ndb, base, w + "[1]", "database");
      int64_t q = static_cast<int64_t>(i);
      if (layout == PositivesLayout::kPairs) {
        auto kr = ScalarRef(*items[0]);
        if (!kr) ThrowInput("{}[0]: expected a query index or name, found a {}", w, py::KindName(items[0]->kind));
        q = query_index(*kr, w + "[0]");
      }
      out[q].insert(out[q].end(), pos.begin(), pos.end());
    }
  }
  for (auto& r : out) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  return out;
}

std::vector<std::vector<int64_t>> ReadPositivesFile(const fs::path& file, std::string format, PositivesLayout layout,
                                                    int64_t base, const Dataset& ds, std::string_view what) {
  if (!PathExists(file)) ThrowInput("{}: positives file {} does not exist", what, file.string());
  if (base != 0 && base != 1) ThrowConfig("{}: index base must be 0 or 1, got {}", what, base);
  if (format == "auto") {
    format = ToLower(file.extension().string());
    if (!format.empty()) format.erase(0, 1);
    if (format == "pickle") format = "pkl";
  }
  const std::string w = fmt::format("{} ({})", what, file.filename().string());
  if (format == "npy") {
    py::Value v;
    v.kind = py::Kind::kNdArray;
    v.array = LoadNpy(file);
    return PositivesFromValue(v, layout, base, ds, w);
  }
  if (format == "pkl") return PositivesFromValue(*py::LoadPickle(file), layout, base, ds, w);

  const size_t nq = ds.q_images.size(), ndb = ds.db_images.size();
  const NameIndex db_names(ds.db_images), q_names(ds.q_images);
  auto ref_of = [](const std::string& s) {
    ImageRef r;
    const std::string t = Trim(s);
    bool digits = !t.empty() && std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (digits) {
      r.index = std::stoll(t);
    } else {
      r.is_name = true;
      r.name = t;
    }
    return r;
  };
  std::vector<std::vector<int64_t>> out(nq);
  if (format == "csv") {
    const CsvTable t = ReadCsv(file, std::nullopt, 0);
    // With a header, the columns `query` and `positive` (else the first two).
    size_t qc = 0, pc = 1;
    if (!t.header.empty()) {
      if (t.FindColumn("query")) qc = t.Column("query");
      if (t.FindColumn("positive")) pc = t.Column("positive");
      // A header whose first field is an index or a query name is data, not a header.
      if (!t.FindColumn("query") && !t.FindColumn("positive"))
        ThrowInput("{}: the header must name the columns 'query' and 'positive' (found: {})", w, Join(t.header, ", "));
    }
    for (size_t r = 0; r < t.rows.size(); ++r) {
      const auto& row = t.rows[r];
      const std::string lw = fmt::format("{} line {}", w, t.lines[r]);
      if (row.size() <= std::max(qc, pc)) ThrowInput("{}: expected a query and a positive, found {} fields", lw, row.size());
      const int64_t q = Resolve({ref_of(row[qc])}, q_names, nq, base, lw, "query")[0];
      out[q].push_back(Resolve({ref_of(row[pc])}, db_names, ndb, base, lw, "database")[0]);
    }
  } else if (format == "txt") {
    std::vector<std::string> lines = Split(ReadFile(file), '\n');
    if (!lines.empty() && Trim(lines.back()).empty()) lines.pop_back();
    if (lines.size() != nq)
      ThrowInput("{}: {} lines for {} queries (line i lists the positives of query i)", w, lines.size(), nq);
    for (size_t i = 0; i < lines.size(); ++i) {
      std::string l = lines[i];
      std::replace(l.begin(), l.end(), ',', ' ');
      std::replace(l.begin(), l.end(), '\t', ' ');
      std::vector<ImageRef> refs;
      for (const auto& tok : Split(l, ' '))
        if (!Trim(tok).empty()) refs.push_back(ref_of(tok));
      out[i] = Resolve(refs, db_names, ndb, base, fmt::format("{} line {}", w, i + 1), "database");
    }
  } else {
    ThrowConfig("{}: positives format '{}' is unknown (expected npy, pkl, csv, txt or auto)", what, format);
  }
  for (auto& r : out) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  return out;
}

Points CoordinatesFromCsv(const CsvTable& t, const std::vector<std::string>& keys, const CoordColumns& c,
                          std::string_view side) {
  size_t nc = 0, xc = 1, yc = 2;
  std::optional<size_t> zc;
  int dims = c.dims;
  if (!t.header.empty()) {
    nc = t.Column(c.name);
    xc = t.Column(c.x);
    yc = t.Column(c.y);
    zc = t.FindColumn(c.z);
    if (dims == 3 && !zc) zc = t.Column(c.z);  // throws naming the columns
    if (dims == 0) dims = zc ? 3 : 2;
  } else {
    if (dims == 0) {
      dims = 2;
      if (!t.rows.empty() && std::all_of(t.rows.begin(), t.rows.end(), [](const auto& r) { return r.size() >= 4; }))
        dims = 3;
    }
    if (dims == 3) zc = 3;
  }
  std::vector<std::string> row_names;
  for (const auto& r : t.rows) row_names.push_back(r.size() > nc ? ImageKey(Trim(r[nc])) : std::string());
  std::unordered_map<std::string, size_t> by_key, by_stem;
  for (size_t i = 0; i < row_names.size(); ++i) {
    if (!by_key.emplace(row_names[i], i).second)
      ThrowInput("{}: image '{}' appears on lines {} and {}", t.file.string(), row_names[i], t.lines[by_key[row_names[i]]],
                 t.lines[i]);
  }
  std::unordered_map<std::string, int> stem_count;
  for (const auto& n : row_names) ++stem_count[Stem(n)];
  for (size_t i = 0; i < row_names.size(); ++i)
    if (stem_count[Stem(row_names[i])] == 1) by_stem.emplace(Stem(row_names[i]), i);
  Points p;
  p.dim = dims;
  std::vector<std::string> missing;
  for (const auto& k : keys) {
    size_t row = SIZE_MAX;
    if (auto a = by_key.find(k); a != by_key.end())
      row = a->second;
    else if (auto b = by_stem.find(Stem(k)); b != by_stem.end())
      row = b->second;
    if (row == SIZE_MAX) {
      missing.push_back(k);
      for (int d = 0; d < dims; ++d) p.xyz.push_back(0.0);
      continue;
    }
    const auto& r = t.rows[row];
    const std::string lw = fmt::format("{} line {}", t.file.string(), t.lines[row]);
    const size_t cols[3] = {xc, yc, zc.value_or(0)};
    for (int d = 0; d < dims; ++d) {
      if (r.size() <= cols[d]) ThrowInput("{}: expected at least {} fields, found {}", lw, cols[d] + 1, r.size());
      p.xyz.push_back(ParseDouble(r[cols[d]], lw));
    }
  }
  if (!missing.empty())
    ThrowInput("{}: no row for {} of {} {} images (first: '{}')", t.file.string(), missing.size(), keys.size(), side,
               missing[0]);
  return p;
}

}  // namespace vpr
