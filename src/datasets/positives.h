// Readers shared by the generic and the dataset adapters: explicit positive lists (npy / pkl / csv / txt)
// and coordinate tables (csv with name, x, y[, z]).
#pragma once

#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "datasets/csv.h"
#include "datasets/dataset.h"
#include "datasets/ground_truth_rules.h"
#include "datasets/py_values.h"

namespace vpr {

// Image name -> index in a list of cache keys, by key and, when unambiguous, by stem (so that tables that
// name images without their extension, like MSLS's `key` column, still match).
class NameIndex {
 public:
  explicit NameIndex(const std::vector<std::string>& keys);
  // -1 when absent.
  int64_t Find(std::string_view name) const;

 private:
  std::unordered_map<std::string, int64_t> by_key_, by_stem_;
};

// How rows of a positives file map to queries:
//  per-query: row i holds the positives of query i (natural order);
//  pairs: each row is [query, positives] (query index or name);
//  row-second: each row is [anything, positives] and row i is query i (VPAir's vpair_gt.npy);
//  auto: pairs when every row is [scalar, sequence], else per-query.
enum class PositivesLayout { kAuto, kPerQuery, kPairs, kRowSecond };
PositivesLayout ParsePositivesLayout(const std::string& s);

// Positives per query (sorted, checked against the database size) from a file; `format` is npy, pkl, csv,
// txt or auto (by extension). Indices count from `base` (0 or 1) and refer to the natural order; names are
// database image names (cache keys or stems). csv: one (query, positive) pair per row, header optional;
// txt: line i lists query i's positives separated by blanks or commas (an empty line = none).
std::vector<std::vector<int64_t>> ReadPositivesFile(const fs::path& file, std::string format, PositivesLayout layout,
                                                    int64_t base, const Dataset& ds, std::string_view what);
std::vector<std::vector<int64_t>> PositivesFromValue(const py::Value& v, PositivesLayout layout, int64_t base,
                                                     const Dataset& ds, std::string_view what);

struct CoordColumns {
  std::string name = "name", x = "x", y = "y", z = "z";
  int dims = 0;  // 0 = 3 when a z column exists (header) or rows have 4 fields, else 2
};
// Coordinates of `keys` (in that order) from a table; throws naming the file, how many images have no row
// and the first of them.
Points CoordinatesFromCsv(const CsvTable& t, const std::vector<std::string>& keys, const CoordColumns& c,
                          std::string_view side);

}  // namespace vpr
