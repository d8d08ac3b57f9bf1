#include "datasets/matfile.h"

#include <matio.h>

#include <cmath>
#include <memory>

#include "datasets/matfile_check.h"
#include "io/hdf5.h"
#include "util/error.h"
#include "util/fs.h"

namespace vpr::mat {
namespace {

size_t Numel(const std::vector<size_t>& dims) {
  size_t n = 1;
  for (size_t d : dims) n *= d;
  return dims.empty() ? 0 : n;
}

std::string DimsText(const std::vector<size_t>& dims) { return fmt::format("{}", fmt::join(dims, "x")); }

void AppendUtf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// One code unit of a char array, whatever width matio kept it in.
uint32_t CharAt(const matvar_t* v, size_t i) {
  switch (v->data_type) {
    case MAT_T_UINT8:
    case MAT_T_INT8:
    case MAT_T_UTF8: return static_cast<const uint8_t*>(v->data)[i];
    case MAT_T_UINT16:
    case MAT_T_INT16:
    case MAT_T_UTF16: return static_cast<const uint16_t*>(v->data)[i];
    case MAT_T_UINT32:
    case MAT_T_INT32:
    case MAT_T_UTF32: return static_cast<const uint32_t*>(v->data)[i];
    default: return 0xFFFFFFFFu;
  }
}

double NumberAt(const matvar_t* v, size_t i, const std::string& path) {
  const void* d = v->data;
  switch (v->class_type) {
    case MAT_C_DOUBLE: return static_cast<const double*>(d)[i];
    case MAT_C_SINGLE: return static_cast<const float*>(d)[i];
    case MAT_C_INT8: return static_cast<const int8_t*>(d)[i];
    case MAT_C_UINT8: return static_cast<const uint8_t*>(d)[i];
    case MAT_C_INT16: return static_cast<const int16_t*>(d)[i];
    case MAT_C_UINT16: return static_cast<const uint16_t*>(d)[i];
    case MAT_C_INT32: return static_cast<const int32_t*>(d)[i];
    case MAT_C_UINT32: return static_cast<const uint32_t*>(d)[i];
    case MAT_C_INT64: return static_cast<double>(static_cast<const int64_t*>(d)[i]);
    case MAT_C_UINT64: return static_cast<double>(static_cast<const uint64_t*>(d)[i]);
    default: ThrowInput("{}: unsupported MAT class {}", path, static_cast<int>(v->class_type));
  }
}

Value Convert(const matvar_t* v, const std::string& path) {
  Value out;
  out.path = path;
  out.dims.assign(v->dims, v->dims + v->rank);
  const size_t n = Numel(out.dims);
  switch (v->class_type) {
    case MAT_C_CELL: {
      out.kind = Kind::kCell;
      for (size_t i = 0; i < n; ++i) {
        matvar_t* c = Mat_VarGetCell(const_cast<matvar_t*>(v), static_cast<int>(i));
        const std::string p = fmt::format("{}{{{}}}", path, i + 1);
        if (!c) ThrowInput("{}: cell element is missing", p);
        out.cells.push_back(Convert(c, p));
      }
      return out;
    }
    case MAT_C_STRUCT: {
      out.kind = Kind::kStruct;
      const unsigned nf = Mat_VarGetNumberOfFields(const_cast<matvar_t*>(v));
      char* const* names = Mat_VarGetStructFieldnames(v);
      for (unsigned f = 0; f < nf; ++f) out.fields.emplace_back(names[f]);
      for (size_t e = 0; e < n; ++e)
        for (unsigned f = 0; f < nf; ++f) {
          matvar_t* c = Mat_VarGetStructFieldByIndex(const_cast<matvar_t*>(v), f, e);
          const std::string p = n > 1 ? fmt::format("{}({}).{}", path, e + 1, out.fields[f])
                                      : fmt::format("{}.{}", path, out.fields[f]);
          if (!c) {
            Value empty;
            empty.path = p;
            empty.dims = {0, 0};
            out.field_values.push_back(empty);
          } else {
            out.field_values.push_back(Convert(c, p));
          }
        }
      return out;
    }
    case MAT_C_CHAR: {
      out.kind = Kind::kChar;
      if (n == 0) {
        out.strings.push_back("");
        return out;
      }
      if (out.dims.size() != 2) ThrowInput("{}: char array of {} dimensions is not supported", path, out.dims.size());
      const size_t rows = out.dims[0], cols = out.dims[1];
      if (!v->data || v->data_size <= 0 || v->nbytes / static_cast<size_t>(v->data_size) < n)
        ThrowInput("{}: char array of {}x{} holds {} bytes of data ({} per char)", path, rows, cols, v->data ? v->nbytes : 0,
                   v->data_size);
      for (size_t r = 0; r < rows; ++r) {
        std::string s;
        for (size_t c = 0; c < cols; ++c) {
          const uint32_t u = CharAt(v, r + c * rows);
          if (u == 0xFFFFFFFFu) ThrowInput("{}: char data of unsupported type {}", path, static_cast<int>(v->data_type));
          AppendUtf8(s, u);
        }
        // Rows of a char matrix are padded with blanks to the longest one.
        if (rows > 1)
          while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
        out.strings.push_back(std::move(s));
      }
      return out;
    }
    case MAT_C_SPARSE: ThrowInput("{}: sparse arrays are not supported", path);
    case MAT_C_EMPTY:
      out.kind = Kind::kNumeric;
      return out;
    default:
      break;
  }
  if (v->class_type == MAT_C_FUNCTION || v->class_type == MAT_C_OBJECT || v->class_type == MAT_C_OPAQUE)
    ThrowInput("{}: MATLAB objects and function handles are not supported", path);
  if (v->isComplex) ThrowInput("{}: complex arrays are not supported", path);
  out.kind = Kind::kNumeric;
  out.numbers.resize(n);
  if (n && !v->data) ThrowInput("{}: array of {} elements has no data", path, n);
  if (n && (v->data_size <= 0 || v->nbytes / static_cast<size_t>(v->data_size) < n))
    ThrowInput("{}: array of {} elements holds {} bytes of data ({} per element)", path, n, v->nbytes, v->data_size);
  for (size_t i = 0; i < n; ++i) out.numbers[i] = NumberAt(v, i, path);
  return out;
}

struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using VarPtr = std::unique_ptr<matvar_t, VarDeleter>;

// matio copies the data passed to Mat_VarCreate (no MAT_F_DONT_COPY_DATA), and a cell's element pointers,
// whose variables it then owns and frees with the cell.
matvar_t* Build(const char* name, const Value& v) {
  std::vector<size_t> dims = v.dims;
  if (dims.size() < 2) dims.resize(2, 1);
  const int rank = static_cast<int>(dims.size());
  switch (v.kind) {
    case Kind::kNumeric: {
      const size_t n = Numel(dims);
      if (n != v.numbers.size())
        Throw("mat writer: {} has dims {} but {} numbers", v.path, DimsText(dims), v.numbers.size());
      return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, rank, dims.data(),
                           n ? const_cast<double*>(v.numbers.data()) : nullptr, 0);
    }
    case Kind::kChar: {
      // One row only (names are written as cells of rows).
      const std::string s = v.strings.empty() ? std::string() : v.strings[0];
      size_t d[2] = {s.empty() ? 0u : 1u, s.size()};
      return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT8, 2, d, s.empty() ? nullptr : const_cast<char*>(s.data()), 0);
    }
    case Kind::kCell: {
      if (Numel(dims) != v.cells.size())
        Throw("mat writer: cell {} has dims {} but {} elements", v.path, DimsText(dims), v.cells.size());
      std::vector<matvar_t*> cells;
      for (const auto& c : v.cells) cells.push_back(Build(nullptr, c));
      return Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, rank, dims.data(), cells.empty() ? nullptr : cells.data(), 0);
    }
    case Kind::kStruct: {
      std::vector<const char*> f;
      for (const auto& s : v.fields) f.push_back(s.c_str());
      std::vector<const char*> terminated = f;
      terminated.push_back(nullptr);  // Mat_VarCreateStruct2 takes a NULL-terminated field list
      matvar_t* s = Mat_VarCreateStruct2(name, rank, dims.data(), terminated.data());
      const size_t n = Numel(dims);
      if (v.field_values.size() != n * f.size())
        Throw("mat writer: struct {} has {} elements x {} fields but {} values", v.path, n, f.size(), v.field_values.size());
      for (size_t e = 0; e < n; ++e)
        for (size_t k = 0; k < f.size(); ++k)
          Mat_VarSetStructFieldByIndex(s, k, e, Build(nullptr, v.field_values[e * f.size() + k]));
      return s;
    }
  }
  return nullptr;
}

}  // namespace

std::string KindName(Kind k) {
  switch (k) {
    case Kind::kNumeric: return "numeric array";
    case Kind::kChar: return "char array";
    case Kind::kCell: return "cell array";
    case Kind::kStruct: return "struct";
  }
  return "?";
}

size_t Value::numel() const { return Numel(dims); }

bool Value::HasField(std::string_view name) const {
  if (kind != Kind::kStruct) return false;
  for (const auto& f : fields)
    if (f == name) return true;
  return false;
}

const Value& Value::Field(std::string_view name, size_t element) const {
  if (kind != Kind::kStruct) ThrowInput("{}: expected a struct, found a {}", path, KindName(kind));
  const size_t n = numel();
  if (element >= n) ThrowInput("{}: struct element {} requested, the struct has {}", path, element + 1, n);
  for (size_t f = 0; f < fields.size(); ++f)
    if (fields[f] == name) return field_values[element * fields.size() + f];
  std::string all;
  for (const auto& f : fields) all += (all.empty() ? "" : ", ") + f;
  ThrowInput("{}: struct has no field '{}' (fields: {})", path, name, all);
}

const std::vector<double>& Value::Numbers() const {
  if (kind != Kind::kNumeric) ThrowInput("{}: expected a numeric array, found a {}", path, KindName(kind));
  return numbers;
}

double Value::Scalar() const {
  const auto& n = Numbers();
  if (n.size() != 1) ThrowInput("{}: expected a scalar, found a {} array", path, DimsText(dims));
  return n[0];
}

std::string Value::String() const {
  if (kind == Kind::kCell && cells.size() == 1) return cells[0].String();
  if (kind != Kind::kChar) ThrowInput("{}: expected a char array, found a {}", path, KindName(kind));
  if (strings.size() != 1) ThrowInput("{}: expected one string, found a {} char matrix", path, DimsText(dims));
  return strings[0];
}

std::vector<std::string> Value::Strings() const {
  if (kind == Kind::kChar) return numel() == 0 ? std::vector<std::string>{} : strings;
  if (kind != Kind::kCell) ThrowInput("{}: expected a cell array of strings, found a {}", path, KindName(kind));
  std::vector<std::string> out;
  out.reserve(cells.size());
  for (const auto& c : cells) out.push_back(c.String());
  return out;
}

std::vector<int64_t> Value::Integers() const {
  const auto& n = Numbers();
  std::vector<int64_t> out;
  out.reserve(n.size());
  for (size_t i = 0; i < n.size(); ++i) {
    const double x = n[i];
    if (!std::isfinite(x) || std::floor(x) != x)
      ThrowInput("{}: element {} is {}, expected an integer", path, i + 1, x);
    constexpr double kLimit = 9223372036854775808.0;  // 2^63
    if (x >= kLimit || x < -kLimit) ThrowInput("{}: element {} is {}, outside the 64-bit integer range", path, i + 1, x);
    out.push_back(static_cast<int64_t>(x));
  }
  return out;
}

Value Value::Number(double v) { return Matrix(1, 1, {v}); }

Value Value::Matrix(size_t rows, size_t cols, std::vector<double> column_major) {
  Value v;
  v.kind = Kind::kNumeric;
  v.dims = {rows, cols};
  v.numbers = std::move(column_major);
  return v;
}

Value Value::Str(std::string s) {
  Value v;
  v.kind = Kind::kChar;
  v.dims = {s.empty() ? 0u : 1u, s.size()};
  v.strings = {std::move(s)};
  return v;
}

Value Value::Cell(size_t rows, size_t cols, std::vector<Value> column_major) {
  Value v;
  v.kind = Kind::kCell;
  v.dims = {rows, cols};
  v.cells = std::move(column_major);
  return v;
}

Value Value::CellColumn(const std::vector<std::string>& strings) {
  std::vector<Value> cells;
  for (const auto& s : strings) cells.push_back(Str(s));
  return Cell(strings.size(), 1, std::move(cells));
}

Value Value::Struct(size_t rows, size_t cols, std::vector<std::string> fields, std::vector<Value> values) {
  Value v;
  v.kind = Kind::kStruct;
  v.dims = {rows, cols};
  v.fields = std::move(fields);
  v.field_values = std::move(values);
  return v;
}

File::File(const fs::path& path) : path_(path) {
  if (!PathExists(path)) ThrowInput("MAT file {} does not exist", path.string());
  // matio trusts the sizes a file declares: check the structure first (v7.3 files are HDF5 files).
  const std::string bytes = ReadFile(path);
  if (bytes.compare(0, 10, "MATLAB 7.3") == 0)
    h5::CheckFileIsolated(path);
  else if (bytes.compare(0, 10, "MATLAB 5.0") == 0)
    CheckV5Structure(bytes, path.string());
  else
    ThrowInput("{} is not a MAT v5 or v7.3 file (its header does not start with 'MATLAB 5.0' or 'MATLAB 7.3'; "
               "MAT v4 files are not supported)", path.string());
  mat_ = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (!mat_) ThrowInput("{} is not a MAT file matio can read (v4, v5, or v7.3 with HDF5)", path.string());
}

File::~File() {
  if (mat_) Mat_Close(static_cast<mat_t*>(mat_));
}

std::vector<std::string> File::VariableNames() const {
  auto* m = static_cast<mat_t*>(mat_);
  std::vector<std::string> names;
  Mat_Rewind(m);
  while (matvar_t* v = Mat_VarReadNextInfo(m)) {
    if (v->name) names.emplace_back(v->name);
    Mat_VarFree(v);
  }
  Mat_Rewind(m);
  return names;
}

bool File::Has(const std::string& name) const {
  auto* m = static_cast<mat_t*>(mat_);
  VarPtr v(Mat_VarReadInfo(m, name.c_str()));
  return v != nullptr;
}

Value File::Read(const std::string& name) const {
  auto* m = static_cast<mat_t*>(mat_);
  VarPtr v(Mat_VarRead(m, name.c_str()));
  if (!v) {
    std::string all;
    for (const auto& n : VariableNames()) all += (all.empty() ? "" : ", ") + n;
    ThrowInput("{}: no variable '{}' (variables: {})", path_.string(), name, all.empty() ? "none" : all);
  }
  return Convert(v.get(), path_.filename().string() + ":" + name);
}

void WriteMatFile(const fs::path& path, const std::vector<std::pair<std::string, Value>>& variables) {
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  fs::remove(path);
  mat_t* m = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  if (!m) Throw("cannot create MAT file {}", path.string());
  for (const auto& [name, value] : variables) {
    VarPtr v(Build(name.c_str(), value));
    if (!v || Mat_VarWrite(m, v.get(), MAT_COMPRESSION_NONE) != 0) {
      Mat_Close(m);
      Throw("cannot write variable '{}' to MAT file {}", name, path.string());
    }
  }
  Mat_Close(m);
}

}  // namespace vpr::mat
