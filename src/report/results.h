// From `vprbench run` result JSONs (written by experiment/pipeline.cc) to tables: loading with validation,
// dotted-path field access, column sources (R@K, mAP, storage, time, any JSON path), row keys and column
// grouping (e.g. rows = method, columns = dataset x {R@1, R@5} like the paper's tables 2 and 3), and the
// paper's number beside each cell (SPEC section 4).
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "report/paper.h"
#include "report/table.h"
#include "util/fs.h"

namespace vpr::report {

using Json = nlohmann::ordered_json;

struct LoadedResult {
  fs::path path;     // empty for results built in memory
  Json json;
  std::string name;  // names in-memory results in messages ("result #2")
  std::string Where() const;  // the path, else the name
};

// A file is one result; a folder means every *.json in it (not recursive, natural order of names) that is a
// result (has "config" and "recall"; other JSON files there, e.g. a sweep manifest, are skipped with a log
// line). Throws InputError naming the file for unreadable or malformed JSON and for results missing
// required fields.
std::vector<LoadedResult> LoadResults(const std::vector<fs::path>& paths);
LoadedResult LoadResult(const fs::path& path);
// The fields every result must have: config (string), dataset.name (string), recall (object of numbers).
void ValidateResult(const Json& j, std::string_view where);

// "options.regions.order", "recall.1", "dataset.image_size.0": object keys and array indices; nullptr if absent.
const Json* FindPath(const Json& j, std::string_view dotted);
// A field as table text: strings as is, integers without decimals, other numbers in their shortest form.
std::string ValueText(const Json& v);

// One column source: SOURCE[:FORMAT][=HEADER], e.g. "R@1", "storage:GiB", "time_s.total:ms=Total (ms)".
// Named sources: R@K, mAP, mAP-<protocol> (result "map", or map.<protocol>), storage (storage_bytes),
// time (retrieval_ms_per_query), total_time (time_s.total), db_segments / n_db, query_segments, dim
// (descriptor_dim), db_images, query_images; anything else is a dotted JSON path.
struct ColumnSpec {
  std::string source;
  std::optional<NumberFormat> format;  // default: chosen by the source
  std::string header;                  // default: chosen by the source
  std::string metric;                  // paper metric name; default: chosen by the source
  static ColumnSpec Parse(std::string_view s);
  static std::vector<ColumnSpec> ParseList(std::string_view comma_separated);
};

// Where a cell's paper key comes from. Each of method/dataset/setting is "row" (the row key), "group" (the
// column group value), "section", "" (method: row; dataset: the group if the columns are grouped by dataset,
// else dataset.name; setting: none), "=TEXT" (a fixed value) or a dotted path into the result (a setting
// taken from a path prints as "<last component>=<value>", e.g. options.regions.order -> "order=3"). A
// result's own "paper" object ({"table", "method", "dataset", "setting"}) overrides these per field, and
// results whose paper.table names another table get no reference.
struct ReferenceSpec {
  const PaperReference* paper = nullptr;
  std::string method, dataset, setting;
  std::map<std::string, std::string> aliases;  // our name -> the paper's (methods, datasets and settings)
};

struct TableSpec {
  std::string rows = "label";  // row key: label | dataset | config | config_id | a dotted path
  std::string row_header;      // default: Method (label), Dataset (dataset), else the path's last component
  std::string sections;        // optional field: rows with equal values form a section (LaTeX \midrule)
  std::string column_group;    // optional field: the columns repeat for each of its values (e.g. dataset)
  std::vector<ColumnSpec> columns;  // empty: R@K for every K of the first result
  bool sort_rows = false;      // natural order of row keys instead of first appearance
  ReferenceSpec reference;
  std::string caption, label;
  void Check() const;
};

// Rows in order of first appearance; two results landing in the same (row, column group) are an error
// naming both files. A value missing in some results prints as missing; a column no result has is an error.
// Results without a "label" get one from the parts of their canonical config strings that differ.
ResultTable FromResults(const std::vector<LoadedResult>& results, const TableSpec& spec);
ResultTable FromResults(const std::vector<Json>& results, const TableSpec& spec);

// The label FromResults gives each result for rows = "label" (explicit labels, else the config difference).
std::vector<std::string> ResultLabels(const std::vector<LoadedResult>& results);
// The row/series key of one result for a TableSpec::rows-style field.
std::string FieldText(const LoadedResult& r, std::string_view field, const std::string& auto_label);

}  // namespace vpr::report
