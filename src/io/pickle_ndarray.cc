// numpy arrays and dtypes of the pickle module: descr parsing, element conversion in C order (also for
// Fortran-ordered data), numpy.dtype pickles to descr strings, and the shape checks every array passes.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <type_traits>

#include "io/pickle.h"
#include "io/pickle_detail.h"
#include "util/error.h"

namespace vpr::py {
namespace detail {

Num NumClass(const DtypeInfo& t) {
  switch (t.kind) {
    case 'f': return (t.itemsize == 2 || t.itemsize == 4 || t.itemsize == 8) ? Num::kFloat : Num::kNone;
    case 'i': return (t.itemsize == 1 || t.itemsize == 2 || t.itemsize == 4 || t.itemsize == 8) ? Num::kSigned : Num::kNone;
    case 'u': return (t.itemsize == 1 || t.itemsize == 2 || t.itemsize == 4 || t.itemsize == 8) ? Num::kUnsigned : Num::kNone;
    case 'b': return t.itemsize == 1 ? Num::kBool : Num::kNone;
    default: return Num::kNone;
  }
}

bool IsDtypeObject(const Value& v) {
  return v.kind == Kind::kObject && v.object.name == "dtype" && v.object.module == "numpy";
}

std::string DescrOfDtype(const Value& dt, std::string_view what) {
  if (!IsDtypeObject(dt)) ThrowInput("{}: expected a numpy dtype, got {}", what, Describe(dt));
  const auto& args = dt.object.args;
  if (!args || args->kind != Kind::kTuple || args->items.empty() || !args->items[0])
    ThrowInput("{}: numpy.dtype without a type name", what);
  const Value& name_v = *args->items[0];
  if (name_v.kind != Kind::kStr && name_v.kind != Kind::kBytes)
    ThrowInput("{}: numpy.dtype name is a {}, expected str", what, KindName(name_v.kind));
  const std::string& name = name_v.s;
  if (name.empty()) ThrowInput("{}: empty numpy.dtype name", what);
  char byteorder = '<';
  int64_t elsize = -1;
  if (const ValuePtr& st = dt.object.state; st) {
    if (st->kind != Kind::kTuple || st->items.size() < 6)
      ThrowInput("{}: numpy.dtype state is {} (expected a tuple of 6 to 9 items)", what, Describe(*st));
    const auto& it = st->items;
    auto is_none = [](const ValuePtr& p) { return !p || p->kind == Kind::kNone; };
    if (it[1] && (it[1]->kind == Kind::kStr || it[1]->kind == Kind::kBytes) && it[1]->s.size() == 1)
      byteorder = it[1]->s[0];
    const bool has_names = it.size() >= 7;
    if (!is_none(it[2])) ThrowInput("{}: numpy subarray dtypes are not supported", what);
    if ((has_names && (!is_none(it[3]) || !is_none(it[4]))) || (!has_names && !is_none(it[3])))
      ThrowInput("{}: structured numpy dtypes (with fields) are not supported", what);
    const ValuePtr& es = it[has_names ? 5 : 4];
    if (es && es->kind == Kind::kInt) elsize = es->i;
  }
  if (byteorder == '=') byteorder = '<';
  const char kind = name[0];
  std::string digits = name.substr(1);
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    ThrowInput("{}: unsupported numpy dtype '{}'", what, name);
  switch (kind) {
    case 'O': return "|O";
    case 'U':
      if ((digits.empty() || digits == "0") && elsize > 0) digits = std::to_string(elsize / 4);
      return std::string(1, byteorder == '|' ? '<' : byteorder) + "U" + digits;
    case 'S':
    case 'V':
      if ((digits.empty() || digits == "0") && elsize > 0) digits = std::to_string(elsize);
      return std::string("|") + kind + digits;
    case 'b':
      return "|b1";
    default:
      if (digits.empty()) ThrowInput("{}: numpy dtype '{}' without a size", what, name);
      if (digits == "1") return std::string("|") + name;
      return std::string(1, byteorder == '|' ? '<' : byteorder) + name;
  }
}

int64_t CheckedProduct(const std::vector<int64_t>& shape, std::string_view what) {
  int64_t n = 1;
  for (int64_t d : shape) {
    if (d < 0) ThrowInput("{}: negative dimension {} in shape {}", what, d, shape);
    if (d != 0 && n > std::numeric_limits<int64_t>::max() / d)
      ThrowInput("{}: shape {} has too many elements", what, shape);
    n *= d;
  }
  return n;
}

}  // namespace detail

using namespace detail;

namespace {

// Calls fn(source element index) for every element in C order (numpy's ravel order), also for arrays stored
// in Fortran order.
template <typename Fn>
void ForEachCOrder(const NdArray& a, Fn&& fn) {
  const int64_t n = a.size();
  if (!a.fortran_order || a.shape.size() < 2 || n == 0) {
    for (int64_t i = 0; i < n; ++i) fn(i);
    return;
  }
  const size_t nd = a.shape.size();
  std::vector<int64_t> fstride(nd, 1), idx(nd, 0);
  for (size_t k = 1; k < nd; ++k) fstride[k] = fstride[k - 1] * a.shape[k - 1];
  int64_t off = 0;
  for (int64_t i = 0; i < n; ++i) {
    fn(off);
    for (size_t k = nd; k-- > 0;) {
      if (++idx[k] < a.shape[k]) {
        off += fstride[k];
        break;
      }
      off -= fstride[k] * (a.shape[k] - 1);
      idx[k] = 0;
    }
  }
}

double ElementDouble(const char* p, const DtypeInfo& t) {
  const bool swap = t.byteorder == '>';
  switch (t.kind) {
    case 'f':
      if (t.itemsize == 2) return HalfToFloat(LoadScalar<uint16_t>(p, swap));
      if (t.itemsize == 4) return LoadScalar<float>(p, swap);
      return LoadScalar<double>(p, swap);
    case 'i':
      if (t.itemsize == 1) return static_cast<int8_t>(*p);
      if (t.itemsize == 2) return LoadScalar<int16_t>(p, swap);
      if (t.itemsize == 4) return LoadScalar<int32_t>(p, swap);
      return static_cast<double>(LoadScalar<int64_t>(p, swap));
    case 'u':
      if (t.itemsize == 1) return static_cast<uint8_t>(*p);
      if (t.itemsize == 2) return LoadScalar<uint16_t>(p, swap);
      if (t.itemsize == 4) return LoadScalar<uint32_t>(p, swap);
      return static_cast<double>(LoadScalar<uint64_t>(p, swap));
    default:  // 'b'
      return *p != 0 ? 1.0 : 0.0;
  }
}

template <typename Out>
std::vector<Out> ConvertNumeric(const NdArray& a, std::string_view what) {
  a.CheckConsistent(what);
  std::vector<Out> out;
  out.reserve(static_cast<size_t>(a.size()));
  if (a.is_object()) {
    for (size_t i = 0; i < a.objects.size(); ++i) {
      const std::string w = fmt::format("{}[{}]", what, i);
      if (!a.objects[i]) ThrowInput("{}: null element", w);
      out.push_back(static_cast<Out>(a.objects[i]->AsDouble(w)));
    }
    return out;
  }
  const DtypeInfo t = ParseDescr(a.dtype, what);
  if (NumClass(t) == Num::kNone)
    ThrowInput("{}: dtype '{}' cannot be converted to numbers (supported: f2 f4 f8 i1-i8 u1-u8 b1)", what, a.dtype);
  const char* base = a.data.data();
  const bool c_order = !a.fortran_order || a.shape.size() < 2;
  if (c_order && t.byteorder != '>' && t.kind == 'f' && (t.itemsize == 4 || t.itemsize == 8)) {
    // Fast path for the common case (PCA components, descriptors): a typed loop, no per-element dispatch.
    out.resize(static_cast<size_t>(a.size()));
    if (t.itemsize == 4) {
      if constexpr (std::is_same_v<Out, float>) {
        if (!out.empty()) std::memcpy(out.data(), base, out.size() * 4);
      } else {
        for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<Out>(LoadScalar<float>(base + 4 * i, false));
      }
    } else {
      for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<Out>(LoadScalar<double>(base + 8 * i, false));
    }
    return out;
  }
  ForEachCOrder(a, [&](int64_t i) { out.push_back(static_cast<Out>(ElementDouble(base + i * t.itemsize, t))); });
  return out;
}

}  // namespace

// -----------------------------------------------------------------------------------------------------------
// Dtypes and arrays

float HalfToFloat(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1f;
  uint32_t mant = h & 0x3ff;
  uint32_t f;
  if (exp == 0) {
    if (mant == 0) {
      f = sign;
    } else {  // subnormal half -> normal float
      exp = 127 - 15 + 1;
      while (!(mant & 0x400)) {
        mant <<= 1;
        --exp;
      }
      mant &= 0x3ff;
      f = sign | (exp << 23) | (mant << 13);
    }
  } else if (exp == 31) {
    f = sign | 0x7f800000u | (mant << 13);
  } else {
    f = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  return std::bit_cast<float>(f);
}

DtypeInfo ParseDescr(std::string_view descr, std::string_view what) {
  DtypeInfo t;
  std::string_view s = descr;
  if (!s.empty() && (s[0] == '<' || s[0] == '>' || s[0] == '|' || s[0] == '=')) {
    t.byteorder = s[0] == '=' ? '<' : s[0];
    s.remove_prefix(1);
  }
  if (s.empty()) ThrowInput("{}: empty dtype '{}'", what, descr);
  t.kind = s[0];
  s.remove_prefix(1);
  int64_t n = 0;
  if (!s.empty()) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), n);
    if (ec != std::errc() || p != s.data() + s.size() || n < 0)
      ThrowInput("{}: unsupported dtype '{}' (structured and parametrised dtypes are not supported)", what, descr);
  }
  switch (t.kind) {
    case 'O':
      if (!s.empty() && n != 8) ThrowInput("{}: unsupported dtype '{}'", what, descr);
      t.itemsize = 8;
      t.byteorder = '|';
      break;
    case 'U':
      if (s.empty()) ThrowInput("{}: dtype '{}' without a length", what, descr);
      t.itemsize = 4 * n;
      if (t.byteorder == '|') t.byteorder = '<';
      break;
    case 'S':
    case 'V':
      if (s.empty()) ThrowInput("{}: dtype '{}' without a length", what, descr);
      t.itemsize = n;
      t.byteorder = '|';
      break;
    case 'b':
    case 'i':
    case 'u':
    case 'f':
    case 'c':
    case 'M':
    case 'm':
      if (s.empty() || n == 0) ThrowInput("{}: dtype '{}' without a size", what, descr);
      if (t.kind == 'b' && n != 1) ThrowInput("{}: unsupported dtype '{}'", what, descr);
      t.itemsize = n;
      if (n == 1) t.byteorder = '|';
      break;
    default:
      ThrowInput("{}: unsupported dtype '{}'", what, descr);
  }
  return t;
}

int64_t NdArray::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

void NdArray::CheckConsistent(std::string_view what) const {
  const int64_t n = CheckedProduct(shape, what);
  if (is_object()) {
    if (static_cast<int64_t>(objects.size()) != n)
      ThrowInput("{}: object array of shape {} holds {} objects, expected {}", what, shape, objects.size(), n);
    return;
  }
  const DtypeInfo t = ParseDescr(dtype, what);
  if (t.itemsize != 0 && n > std::numeric_limits<int64_t>::max() / t.itemsize)
    ThrowInput("{}: shape {} of {} is too large", what, shape, dtype);
  const int64_t want = n * t.itemsize;
  if (static_cast<int64_t>(data.size()) != want)
    ThrowInput("{}: array of shape {} and dtype {} needs {} bytes of data, has {}", what, shape, dtype, want,
               data.size());
}

std::vector<double> NdArray::ToDoubles(std::string_view what) const { return ConvertNumeric<double>(*this, what); }
std::vector<float> NdArray::ToFloats(std::string_view what) const { return ConvertNumeric<float>(*this, what); }

std::vector<int64_t> NdArray::ToInt64s(std::string_view what) const {
  CheckConsistent(what);
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(size()));
  if (is_object()) {
    for (size_t i = 0; i < objects.size(); ++i) {
      const std::string w = fmt::format("{}[{}]", what, i);
      if (!objects[i]) ThrowInput("{}: null element", w);
      out.push_back(objects[i]->AsInt(w));
    }
    return out;
  }
  const DtypeInfo t = ParseDescr(dtype, what);
  const Num c = NumClass(t);
  if (c != Num::kSigned && c != Num::kUnsigned && c != Num::kBool)
    ThrowInput("{}: dtype '{}' is not an integer type", what, dtype);
  const bool swap = t.byteorder == '>';
  const char* base = data.data();
  ForEachCOrder(*this, [&](int64_t i) {
    const char* p = base + i * t.itemsize;
    int64_t v = 0;
    if (c == Num::kBool) v = *p != 0;
    else if (c == Num::kSigned) {
      switch (t.itemsize) {
        case 1: v = static_cast<int8_t>(*p); break;
        case 2: v = LoadScalar<int16_t>(p, swap); break;
        case 4: v = LoadScalar<int32_t>(p, swap); break;
        default: v = LoadScalar<int64_t>(p, swap);
      }
    } else {
      switch (t.itemsize) {
        case 1: v = static_cast<uint8_t>(*p); break;
        case 2: v = LoadScalar<uint16_t>(p, swap); break;
        case 4: v = LoadScalar<uint32_t>(p, swap); break;
        default: {
          const uint64_t u = LoadScalar<uint64_t>(p, swap);
          if (u > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))
            ThrowInput("{}: uint64 value {} does not fit in int64", what, u);
          v = static_cast<int64_t>(u);
        }
      }
    }
    out.push_back(v);
  });
  return out;
}

std::vector<std::string> NdArray::ToStrings(std::string_view what) const {
  CheckConsistent(what);
  std::vector<std::string> out;
  out.reserve(static_cast<size_t>(size()));
  if (is_object()) {
    for (size_t i = 0; i < objects.size(); ++i) {
      const Value* v = objects[i].get();
      if (!v || (v->kind != Kind::kStr && v->kind != Kind::kBytes))
        ThrowInput("{}[{}]: expected a str, got {}", what, i, v ? Describe(*v) : "null");
      out.push_back(v->s);
    }
    return out;
  }
  const DtypeInfo t = ParseDescr(dtype, what);
  if (t.kind != 'U' && t.kind != 'S')
    ThrowInput("{}: dtype '{}' is not a string type (expected <U, |S or object)", what, dtype);
  const char* base = data.data();
  ForEachCOrder(*this, [&](int64_t i) {
    const char* p = base + i * t.itemsize;
    std::string s;
    if (t.kind == 'S') {
      size_t n = static_cast<size_t>(t.itemsize);
      while (n > 0 && p[n - 1] == '\0') --n;  // numpy strips trailing NULs
      s.assign(p, n);
    } else {
      size_t n = static_cast<size_t>(t.itemsize / 4);
      while (n > 0 && LoadScalar<uint32_t>(p + 4 * (n - 1), t.byteorder == '>') == 0) --n;
      for (size_t k = 0; k < n; ++k) {
        const uint32_t cp = LoadScalar<uint32_t>(p + 4 * k, t.byteorder == '>');
        if (cp > 0x10ffff) ThrowInput("{}[{}]: invalid code point U+{:X}", what, i, cp);
        AppendUtf8(s, cp);
      }
    }
    out.push_back(std::move(s));
  });
  return out;
}

namespace {
template <typename T>
NdArray FromValues(std::string dtype, std::vector<int64_t> shape, const std::vector<T>& v) {
  NdArray a;
  a.dtype = std::move(dtype);
  a.shape = std::move(shape);
  if (CheckedProduct(a.shape, "array") != static_cast<int64_t>(v.size()))
    Throw("array of shape {} cannot hold {} values", a.shape, v.size());
  if (!v.empty()) a.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  return a;
}
}  // namespace

NdArray NdArray::FromFloats(std::vector<int64_t> shape, const std::vector<float>& v) {
  return FromValues("<f4", std::move(shape), v);
}
NdArray NdArray::FromDoubles(std::vector<int64_t> shape, const std::vector<double>& v) {
  return FromValues("<f8", std::move(shape), v);
}
NdArray NdArray::FromInt64s(std::vector<int64_t> shape, const std::vector<int64_t>& v) {
  return FromValues("<i8", std::move(shape), v);
}
NdArray NdArray::FromStrings(std::vector<int64_t> shape, const std::vector<std::string>& v) {
  std::vector<std::vector<char32_t>> cps(v.size());
  size_t width = 1;  // numpy's minimum, also for all-empty strings
  for (size_t i = 0; i < v.size(); ++i) {
    if (!DecodeUtf8(v[i], cps[i])) Throw("string {} is not valid UTF-8: '{}'", i, Printable(v[i]));
    width = std::max(width, cps[i].size());
  }
  std::vector<uint32_t> units(v.size() * width, 0);
  for (size_t i = 0; i < v.size(); ++i)
    for (size_t k = 0; k < cps[i].size(); ++k) units[i * width + k] = cps[i][k];
  NdArray out;
  out.dtype = "<U" + std::to_string(width);
  out.shape = std::move(shape);
  if (CheckedProduct(out.shape, "array") != static_cast<int64_t>(v.size()))
    Throw("array of shape {} cannot hold {} strings", out.shape, v.size());
  if (!units.empty()) out.data.assign(reinterpret_cast<const char*>(units.data()), units.size() * 4);
  return out;
}
NdArray NdArray::FromObjects(std::vector<int64_t> shape, std::vector<ValuePtr> v) {
  NdArray a;
  a.dtype = "|O";
  a.shape = std::move(shape);
  if (CheckedProduct(a.shape, "array") != static_cast<int64_t>(v.size()))
    Throw("object array of shape {} cannot hold {} values", a.shape, v.size());
  a.objects = std::move(v);
  return a;
}

}  // namespace vpr::py
