#include "datasets/csv.h"

#include <cstdlib>

#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

bool LooksNumeric(const std::string& s) {
  const std::string t = Trim(s);
  if (t.empty()) return false;
  char* end = nullptr;
  std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

}  // namespace

std::vector<std::vector<std::string>> ParseCsv(std::string_view text, const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  size_t line = 1;
  auto end_row = [&] {
    row.push_back(field);
    field.clear();
    // A line holding nothing at all is skipped; "a," keeps its empty trailing field.
    if (!(row.size() == 1 && row[0].empty() && !any)) rows.push_back(std::move(row));
    row.clear();
    any = false;
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
      any = true;
    } else if (c == '\n') {
      end_row();
      ++line;
    } else if (c != '\r') {
      field += c;
      any = true;
    }
  }
  if (quoted) ThrowInput("{}: unterminated quoted field at line {}", file.string(), line);
  if (!field.empty() || !row.empty()) end_row();
  return rows;
}

CsvTable ReadCsv(const fs::path& file, std::optional<bool> has_header, size_t numeric_probe) {
  if (!PathExists(file)) ThrowInput("CSV file {} does not exist", file.string());
  CsvTable t;
  t.file = file;
  auto rows = ParseCsv(ReadFile(file), file);
  // Line numbers: rows are not multi-line in practice; count data rows from the first line.
  size_t first = 0;
  if (!rows.empty()) {
    bool header = has_header.value_or(false);
    if (!has_header) header = rows[0].size() <= numeric_probe || !LooksNumeric(rows[0][numeric_probe]);
    if (header) {
      t.header = rows[0];
      for (auto& h : t.header) h = Trim(h);
      first = 1;
    }
  }
  for (size_t i = first; i < rows.size(); ++i) {
    t.rows.push_back(std::move(rows[i]));
    t.lines.push_back(i + 1);
  }
  return t;
}

std::optional<size_t> CsvTable::FindColumn(std::string_view name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  return std::nullopt;
}

size_t CsvTable::Column(std::string_view name) const {
  if (auto c = FindColumn(name)) return *c;
  if (header.empty()) ThrowInput("{}: needs a header row with a column '{}' (the file has no header)", file.string(), name);
  ThrowInput("{}: no column '{}' (columns: {})", file.string(), name, Join(header, ", "));
}

}  // namespace vpr
