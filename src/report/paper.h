// The paper's own numbers (SPEC section 4: the reference column of every regenerated table), transcribed
// from the LaTeX source into results/paper/<table>.yaml, one file per table (schema: docs/report.md).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "report/table.h"
#include "util/fs.h"

namespace vpr::report {

struct PaperMetric {
  std::string name;
  std::string unit;    // percent | count | ratio | GiB | ms | s | text
  std::string header;  // the column as printed
};

struct PaperEntry {
  std::string method;   // "" for tables without a method (table 1)
  std::string dataset;  // "" for dataset-independent columns (Dim in table 8)
  std::string setting;  // "" or key=value telling rows of one method apart (order=2, psi=0.4, patch=16x16)
  std::string metric;   // a key of PaperReference::metrics
  std::optional<double> value;  // as printed, in the metric's unit (percent for recall); null for "-"
  std::string text;     // value of text metrics (unit text)
  std::string printed;  // the cell as printed ("92K", "100", "-"); defaults to the value as written in the file
  std::string mark;     // "" | bold | underline | italic (the paper's typesetting of best / second best)
  int line = 0;         // 1-based line in the YAML file
  std::string Describe() const;  // "method 'X', dataset 'Y', setting 'Z', metric 'R@1'"
};

struct PaperReference {
  fs::path path;
  std::string schema, id, caption, latex_label, source, layout;
  int number = 0;
  bool supplementary = false;
  std::vector<std::string> notes;
  std::vector<PaperMetric> metrics;  // in file order
  // aliases[field][alias] = canonical name, field one of method, dataset, setting, metric.
  std::map<std::string, std::map<std::string, std::string>> aliases;
  std::vector<PaperEntry> entries;

  const PaperMetric* Metric(std::string_view name) const;
  // Names compare after NormalizeKey and the file's aliases, so "segvlad-pret (d)" finds "SegVLAD-PreT (D)".
  const PaperEntry* Find(std::string_view method, std::string_view dataset, std::string_view metric,
                         std::string_view setting = "") const;
  // As Find, but throws InputError naming the file and listing the methods, datasets, settings and metrics.
  const PaperEntry& Get(std::string_view method, std::string_view dataset, std::string_view metric,
                        std::string_view setting = "") const;
  // Get(...).value; throws if the printed cell is not a number.
  double Value(std::string_view method, std::string_view dataset, std::string_view metric,
               std::string_view setting = "") const;

  std::vector<std::string> Methods() const;   // distinct, in file order
  std::vector<std::string> Datasets() const;
  std::vector<std::string> Settings() const;
};

// Reads and validates one file: known schema, metrics with known units, entries naming declared metrics,
// numeric values (or null), no two entries with the same (method, dataset, setting, metric).
PaperReference LoadPaperReference(const fs::path& path);
// Every *.yaml in a folder, in natural order of file names.
std::vector<PaperReference> LoadPaperReferences(const fs::path& dir);

// Lower-case letters, digits and '@' only: "Pitts-30K" -> "pitts30k", "SegVLAD-PreT (D)" -> "segvladpretd".
std::string NormalizeKey(std::string_view s);

// The number in a report column's canonical unit (fraction for percent, bytes for GiB, seconds for ms).
double PaperToCanonical(const PaperMetric& metric, double value);
// Whether a paper unit can be compared with a column format (percent with pct, GiB with bytes, ...).
bool UnitMatches(const PaperMetric& metric, const NumberFormat& format);

// The paper's table as printed: rows = (method, setting), columns = dataset groups x metrics, text cells.
ResultTable PaperTable(const PaperReference& ref);

}  // namespace vpr::report
