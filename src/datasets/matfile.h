// MATLAB MAT files (v5, and v7.3 when matio was built with HDF5) read through matio into a plain value
// tree: numeric and logical arrays as doubles, char arrays as strings, cells and structs as children. Used
// for pitts30k_test.mat (struct dbStruct) and revisitop's gnd_*.mat. The writer builds the same trees into
// a MAT v5 file (for test fixtures and synthetic layouts).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "util/fs.h"

namespace vpr::mat {

enum class Kind { kNumeric, kChar, kCell, kStruct };

struct Value {
  Kind kind = Kind::kNumeric;
  std::vector<size_t> dims;          // MATLAB dimensions (at least 2)
  std::vector<double> numbers;       // kNumeric: column-major
  std::vector<std::string> strings;  // kChar: one string per row of the char matrix (UTF-8)
  std::vector<Value> cells;          // kCell: column-major
  std::vector<std::string> fields;   // kStruct: field names
  std::vector<Value> field_values;   // kStruct: element e, field f at e * fields.size() + f
  std::string path;                  // "file.mat:dbStruct.utmDb" (for error messages)

  size_t numel() const;
  // Checked access; errors name `path`, the expected and the actual kind / size.
  const Value& Field(std::string_view name, size_t element = 0) const;
  bool HasField(std::string_view name) const;
  const std::vector<double>& Numbers() const;
  double Scalar() const;
  std::string String() const;                // a char row vector (or a 1x1 cell holding one)
  std::vector<std::string> Strings() const;  // a cell array of char rows, or a char matrix (one per row)
  std::vector<int64_t> Integers() const;     // numeric with integral values

  static Value Number(double v);
  static Value Matrix(size_t rows, size_t cols, std::vector<double> column_major);
  static Value Row(std::vector<double> v) { const size_t n = v.size(); return Matrix(n ? 1 : 0, n, std::move(v)); }
  static Value Str(std::string s);
  static Value Cell(size_t rows, size_t cols, std::vector<Value> column_major);
  static Value CellColumn(const std::vector<std::string>& strings);  // rows x 1 cell of char rows
  static Value Struct(size_t rows, size_t cols, std::vector<std::string> fields, std::vector<Value> values);
};

std::string KindName(Kind k);

class File {
 public:
  explicit File(const fs::path& path);  // throws InputError naming the file when it cannot be opened
  ~File();
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  std::vector<std::string> VariableNames() const;
  bool Has(const std::string& name) const;
  Value Read(const std::string& name) const;  // throws naming the file and the variable
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  void* mat_ = nullptr;
};

// Writes variables into a new MAT v5 file (uncompressed).
void WriteMatFile(const fs::path& path, const std::vector<std::pair<std::string, Value>>& variables);

}  // namespace vpr::mat
