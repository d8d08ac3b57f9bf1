// A small CSV reader for ground-truth tables (MSLS postprocessed.csv, coordinates files, positive pairs):
// comma separated, double-quoted fields with "" escapes, \r\n or \n line ends, blank lines skipped.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "util/fs.h"

namespace vpr {

struct CsvTable {
  fs::path file;
  std::vector<std::string> header;             // empty when the file has no header
  std::vector<std::vector<std::string>> rows;  // data rows (line numbers in `lines`, 1-based)
  std::vector<size_t> lines;
  // Column index of a header name; throws naming the file and the available columns when absent.
  size_t Column(std::string_view name) const;
  std::optional<size_t> FindColumn(std::string_view name) const;
};

// has_header: true, false, or nullopt = guess (the first row is a header when its field `numeric_probe` is
// not a number).
CsvTable ReadCsv(const fs::path& file, std::optional<bool> has_header = std::nullopt, size_t numeric_probe = 1);
std::vector<std::vector<std::string>> ParseCsv(std::string_view text, const fs::path& file_for_errors);

}  // namespace vpr
