// A small table model for result reports and its writers: GitHub Markdown, LaTeX (booktabs) and CSV
// (RFC 4180). Cells hold numbers in a canonical unit per column kind (recall as a fraction, storage in bytes,
// durations in seconds) so that the same table prints as 72.4 / 0.98 GiB / 3.1 ms in every format, and the
// paper's number ("reference", SPEC section 4: the paper is the reference column) can sit beside ours with a
// delta.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vpr::report {

enum class Align { kLeft, kCenter, kRight };

// How a column's numbers print. Canonical units: kPercent holds fractions (0.724 prints 72.4), kBytes holds
// bytes, kDuration holds seconds; kNumber and kInteger print the value as is.
struct NumberFormat {
  enum class Kind { kText, kNumber, kInteger, kPercent, kBytes, kDuration };
  Kind kind = Kind::kNumber;
  int decimals = 1;
  // kBytes: "auto" (binary units chosen per value, suffix printed), "B" (raw bytes), "KiB" "MiB" "GiB" (2^10k)
  // or "KB" "MB" "GB" (10^3k), printed without a suffix (the header names the unit). kDuration: "ms" | "s".
  std::string unit;

  static NumberFormat Text() { return {Kind::kText, 0, ""}; }
  static NumberFormat Number(int decimals = 3) { return {Kind::kNumber, decimals, ""}; }
  static NumberFormat Integer() { return {Kind::kInteger, 0, ""}; }
  static NumberFormat Percent(int decimals = 1) { return {Kind::kPercent, decimals, ""}; }
  static NumberFormat Bytes(std::string unit = "auto", int decimals = 2) { return {Kind::kBytes, decimals, unit}; }
  static NumberFormat Duration(std::string unit = "ms", int decimals = 1) { return {Kind::kDuration, decimals, unit}; }

  // "pct" "pct2" "f3" "int" "text" "bytes" "bytes1" "raw" "GiB" "GiB3" "MB" "ms" "ms2" "s" "s3": a name and an
  // optional number of decimals. Throws ConfigError naming the string.
  static NumberFormat Parse(std::string_view spec);
  std::string Name() const;  // inverse of Parse
  void Check() const;

  std::string Format(double value) const;
  // A signed difference in the printed unit ("+0.7", "-1.2"; percentage points for kPercent).
  std::string FormatDelta(double delta) const;
  // The unit a header should name for this format ("%", "GiB", "ms"; "" when the cell prints its own).
  std::string UnitLabel() const;
  // The printed number's scale: canonical value * Scale() = printed value (e.g. 100 for kPercent).
  double Scale() const;
};

enum class Better { kNone, kHigher, kLower };

struct Column {
  std::string header;
  std::string group;  // consecutive columns with the same non-empty group share a spanning header
  Align align = Align::kRight;
  NumberFormat format;
  Better better = Better::kNone;  // which values WriteOptions::bold_best marks
};

struct Cell {
  std::optional<double> value;      // canonical unit of the column's kind; absent = no value
  std::string text;                 // printed instead of value when not empty (and for kText columns)
  std::optional<double> reference;  // the paper's value, same canonical unit
  std::string reference_text;       // the paper's printed form when it is not a plain number
  static Cell Of(double v) { Cell c; c.value = v; return c; }
  static Cell Text(std::string t) { Cell c; c.text = std::move(t); return c; }
};

struct Row {
  std::string label;
  std::string section;  // rows with different sections are separated (\midrule in LaTeX)
  std::vector<Cell> cells;
};

struct ResultTable {
  std::string row_header = "Method";
  std::vector<Column> columns;
  std::vector<Row> rows;
  std::string caption, label;         // LaTeX \caption / \label (the table environment is written if set)
  std::vector<std::string> warnings;  // e.g. cells whose paper value was not found

  bool HasReference() const;
  // Every row has one cell per column; formats are valid. Throws Error naming the row.
  void Check() const;
};

enum class ReferenceStyle {
  kNone,     // ours only
  kInline,   // "72.4 (paper 73.1, -0.7)"
  kColumns,  // "R@1", "R@1 paper", "R@1 Δ" as separate columns
};

struct WriteOptions {
  ReferenceStyle reference = ReferenceStyle::kInline;
  bool delta = true;        // show ours - paper
  bool bold_best = false;   // mark the best value of columns with Better != kNone
  bool crlf = true;         // CSV line ends (RFC 4180 says CRLF)
  std::string missing = "-";  // printed for absent values (Markdown, LaTeX: "--"; CSV: empty)
};

std::string ToMarkdown(const ResultTable& table, const WriteOptions& options = {});
std::string ToLatex(const ResultTable& table, const WriteOptions& options = {});
// CSV always writes references as separate columns (inline text would not be a number).
std::string ToCsv(const ResultTable& table, const WriteOptions& options = {});
// An HTML <table> fragment (class "results"; groups as a spanning header row, bold best as <b>), for the
// self-contained HTML page of src/viz/html.h.
std::string ToHtml(const ResultTable& table, const WriteOptions& options = {});
// &, <, >, " as HTML entities.
std::string EscapeHtml(std::string_view s);
// format: "md" | "markdown" | "tex" | "latex" | "csv".
std::string Render(const ResultTable& table, std::string_view format, const WriteOptions& options = {});
// The file extension for a format name ("md", "tex", "csv").
std::string FormatExtension(std::string_view format);

// LaTeX text-mode escaping of \ { } $ & % # _ ~ ^, and Δ × ± µ as math.
std::string EscapeLatex(std::string_view s);
// One RFC 4180 field: quoted (with "" for ") when it holds , " CR or LF, or has leading/trailing spaces.
std::string CsvField(std::string_view s);
// Markdown table cell text: | escaped, newlines to spaces.
std::string EscapeMarkdownCell(std::string_view s);

}  // namespace vpr::report
