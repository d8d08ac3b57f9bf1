#include "datasets/py_values.h"

#include <cmath>

#include "util/error.h"

namespace vpr {
namespace {

char DtypeKind(const std::string& dtype) {
  // numpy descr strings: byte-order char then kind then size ("<i8", "|b1", "<U27", "|O").
  if (dtype.empty()) return '?';
  const char c0 = dtype[0];
  if (c0 == '<' || c0 == '>' || c0 == '|' || c0 == '=') return dtype.size() > 1 ? dtype[1] : '?';
  return c0;
}

bool IsStringDtype(const std::string& d) { return DtypeKind(d) == 'U' || DtypeKind(d) == 'S'; }

ImageRef IndexRef(double x, std::string_view what) {
  if (!std::isfinite(x) || std::floor(x) != x) ThrowInput("{}: {} is not an image index", what, x);
  ImageRef r;
  r.index = static_cast<int64_t>(x);
  return r;
}

ImageRef NameRef(std::string s) {
  ImageRef r;
  r.is_name = true;
  r.name = std::move(s);
  return r;
}

}  // namespace

bool IsSequenceValue(const py::Value& v) {
  if (v.kind == py::Kind::kList || v.kind == py::Kind::kTuple) return true;
  return v.kind == py::Kind::kNdArray && !v.array.shape.empty();
}

std::optional<ImageRef> ScalarRef(const py::Value& v) {
  switch (v.kind) {
    case py::Kind::kInt: {
      ImageRef r;
      r.index = v.i;
      return r;
    }
    case py::Kind::kBool: return IndexRef(v.b ? 1 : 0, "");
    case py::Kind::kFloat:
      if (!std::isfinite(v.f) || std::floor(v.f) != v.f) return std::nullopt;
      return IndexRef(v.f, "");
    case py::Kind::kStr:
    case py::Kind::kBytes: return NameRef(v.s);
    case py::Kind::kNdArray:
      if (!v.array.shape.empty()) return std::nullopt;
      if (v.array.is_object()) return v.array.objects.empty() ? std::nullopt : ScalarRef(*v.array.objects[0]);
      if (IsStringDtype(v.array.dtype)) return NameRef(v.array.ToStrings("0-d array")[0]);
      {
        const double x = v.array.ToDoubles("0-d array")[0];
        if (!std::isfinite(x) || std::floor(x) != x) return std::nullopt;
        return IndexRef(x, "");
      }
    default: return std::nullopt;
  }
}

std::vector<ImageRef> RefsOf(const py::Value& v, std::string_view what) {
  std::vector<ImageRef> out;
  if (auto s = ScalarRef(v)) {
    out.push_back(*s);
    return out;
  }
  if (v.kind == py::Kind::kNone) return out;
  if (v.kind == py::Kind::kList || v.kind == py::Kind::kTuple || v.kind == py::Kind::kSet) {
    for (size_t i = 0; i < v.items.size(); ++i) {
      auto r = ScalarRef(*v.items[i]);
      if (!r) ThrowInput("{}[{}]: expected an image index or name, found a {}", what, i, py::KindName(v.items[i]->kind));
      out.push_back(*r);
    }
    return out;
  }
  if (v.kind == py::Kind::kNdArray) {
    const auto& a = v.array;
    const std::string w(what);
    if (a.is_object()) {
      for (size_t i = 0; i < a.objects.size(); ++i) {
        auto r = ScalarRef(*a.objects[i]);
        if (!r) ThrowInput("{}[{}]: expected an image index or name, found a {}", what, i, py::KindName(a.objects[i]->kind));
        out.push_back(*r);
      }
    } else if (IsStringDtype(a.dtype)) {
      for (auto& s : a.ToStrings(w)) out.push_back(NameRef(std::move(s)));
    } else {
      for (double x : a.ToDoubles(w)) out.push_back(IndexRef(x, what));
    }
    return out;
  }
  ThrowInput("{}: expected a list of image indices or names, found a {}", what, py::KindName(v.kind));
}

std::vector<py::ValuePtr> TopRows(const py::Value& v, std::string_view what) {
  if (v.kind == py::Kind::kList || v.kind == py::Kind::kTuple) return v.items;
  if (v.kind != py::Kind::kNdArray || v.array.shape.empty())
    ThrowInput("{}: expected a list or an array of rows, found a {}", what, py::KindName(v.kind));
  const auto& a = v.array;
  const std::string w(what);
  const int64_t n = a.shape[0];
  const int64_t k = a.shape.size() >= 2 ? a.size() / std::max<int64_t>(n, 1) : 1;
  if (a.shape.size() > 2) ThrowInput("{}: expected a 1-D or 2-D array, found {} dimensions", what, a.shape.size());
  std::vector<py::ValuePtr> elems;
  if (a.is_object()) {
    elems = a.objects;
  } else if (IsStringDtype(a.dtype)) {
    for (auto& s : a.ToStrings(w)) elems.push_back(py::Value::Str(std::move(s)));
  } else {
    for (double x : a.ToDoubles(w)) {
      if (std::isfinite(x) && std::floor(x) == x && std::abs(x) < 9e15)
        elems.push_back(py::Value::Int(static_cast<int64_t>(x)));
      else
        elems.push_back(py::Value::Float(x));
    }
  }
  if (a.shape.size() == 1) return elems;
  std::vector<py::ValuePtr> rows;
  for (int64_t r = 0; r < n; ++r)
    rows.push_back(py::Value::Tuple(std::vector<py::ValuePtr>(elems.begin() + r * k, elems.begin() + (r + 1) * k)));
  return rows;
}

Points PointsOf(const py::Value& v, int dims, std::string_view what) {
  Points p;
  p.dim = dims;
  if (v.kind == py::Kind::kNdArray && !v.array.is_object()) {
    const auto& a = v.array;
    if (a.shape.size() != 2 || a.shape[1] < dims)
      ThrowInput("{}: expected a coordinates array [n, >= {}], found shape [{}]", what, dims, fmt::join(a.shape, ", "));
    const std::vector<double> x = a.ToDoubles(std::string(what));
    const int64_t k = a.shape[1];
    for (int64_t r = 0; r < a.shape[0]; ++r)
      for (int d = 0; d < dims; ++d) p.xyz.push_back(x[r * k + d]);
    return p;
  }
  const std::vector<py::ValuePtr> rows = TopRows(v, what);
  for (size_t r = 0; r < rows.size(); ++r) {
    const std::string w = fmt::format("{}[{}]", what, r);
    std::vector<double> xs;
    const py::Value& row = *rows[r];
    if (row.kind == py::Kind::kNdArray && !row.array.is_object()) {
      xs = row.array.ToDoubles(w);
    } else {
      if (!IsSequenceValue(row)) ThrowInput("{}: expected a coordinate pair, found a {}", w, py::KindName(row.kind));
      for (const auto& e : TopRows(row, w)) xs.push_back(e->AsDouble(w));
    }
    if (xs.size() < static_cast<size_t>(dims))
      ThrowInput("{}: expected at least {} coordinates, found {}", w, dims, xs.size());
    for (int d = 0; d < dims; ++d) p.xyz.push_back(xs[d]);
  }
  return p;
}

Points PointsOfAllColumns(const py::Value& v, std::string_view what) {
  int64_t k = 0;
  if (v.kind == py::Kind::kNdArray && !v.array.is_object()) {
    if (v.array.shape.size() != 2 || v.array.shape[1] < 1)
      ThrowInput("{}: expected a coordinates array [n, k], found shape [{}]", what, fmt::join(v.array.shape, ", "));
    k = v.array.shape[1];
  } else {
    const std::vector<py::ValuePtr> rows = TopRows(v, what);
    for (size_t r = 0; r < rows.size(); ++r) {
      const py::Value& row = *rows[r];
      const int64_t n = row.kind == py::Kind::kNdArray && !row.array.is_object()
                            ? row.array.size()
                            : (IsSequenceValue(row) ? static_cast<int64_t>(TopRows(row, what).size()) : 0);
      if (r == 0) k = n;
      if (n != k || n < 1)
        ThrowInput("{}[{}]: has {} coordinates but row 0 has {} (all rows need the same columns)", what, r, n, k);
    }
  }
  return PointsOf(v, static_cast<int>(k), what);
}

}  // namespace vpr
