// Restricted unpickler and numpy-compatible pickler (SPEC section 3, last paragraph: pickles are read as plain
// data; no global outside a fixed list is ever resolved and nothing is executed). The allowed callables are
// emulated here: numpy array / dtype / scalar reconstruction, _codecs.encode (Python 3 bytes at protocol 2),
// OrderedDict, set/frozenset/bytes/bytearray, copyreg._reconstructor and torch's tensor rebuild functions.
#include "io/pickle.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <set>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>

#include "util/error.h"

namespace vpr::py {
namespace {

// Opcodes (CPython Lib/pickle.py names).
enum : uint8_t {
  kMark = '(', kStop = '.', kPop = '0', kPopMark = '1', kDup = '2', kFloat = 'F', kInt = 'I', kBinInt = 'J',
  kBinInt1 = 'K', kLong = 'L', kBinInt2 = 'M', kNone = 'N', kPersId = 'P', kBinPersId = 'Q', kReduce = 'R',
  kString = 'S', kBinString = 'T', kShortBinString = 'U', kUnicode = 'V', kBinUnicode = 'X', kAppend = 'a',
  kBuild = 'b', kGlobal = 'c', kDict = 'd', kEmptyDict = '}', kAppends = 'e', kGet = 'g', kBinGet = 'h',
  kInst = 'i', kLongBinGet = 'j', kList = 'l', kEmptyList = ']', kObj = 'o', kPut = 'p', kBinPut = 'q',
  kLongBinPut = 'r', kSetItem = 's', kTuple = 't', kEmptyTuple = ')', kSetItems = 'u', kBinFloat = 'G',
  kProto = 0x80, kNewObj = 0x81, kExt1 = 0x82, kExt2 = 0x83, kExt4 = 0x84, kTuple1 = 0x85, kTuple2 = 0x86,
  kTuple3 = 0x87, kNewTrue = 0x88, kNewFalse = 0x89, kLong1 = 0x8a, kLong4 = 0x8b, kBinBytes = 'B',
  kShortBinBytes = 'C', kShortBinUnicode = 0x8c, kBinUnicode8 = 0x8d, kBinBytes8 = 0x8e, kEmptySet = 0x8f,
  kAddItems = 0x90, kFrozenSet = 0x91, kNewObjEx = 0x92, kStackGlobal = 0x93, kMemoize = 0x94, kFrame = 0x95,
  kByteArray8 = 0x96, kNextBuffer = 0x97, kReadonlyBuffer = 0x98,
};

const char* OpName(uint8_t op) {
  switch (op) {
    case kMark: return "MARK";
    case kStop: return "STOP";
    case kPop: return "POP";
    case kPopMark: return "POP_MARK";
    case kDup: return "DUP";
    case kFloat: return "FLOAT";
    case kInt: return "INT";
    case kBinInt: return "BININT";
    case kBinInt1: return "BININT1";
    case kLong: return "LONG";
    case kBinInt2: return "BININT2";
    case kNone: return "NONE";
    case kPersId: return "PERSID";
    case kBinPersId: return "BINPERSID";
    case kReduce: return "REDUCE";
    case kString: return "STRING";
    case kBinString: return "BINSTRING";
    case kShortBinString: return "SHORT_BINSTRING";
    case kUnicode: return "UNICODE";
    case kBinUnicode: return "BINUNICODE";
    case kAppend: return "APPEND";
    case kBuild: return "BUILD";
    case kGlobal: return "GLOBAL";
    case kDict: return "DICT";
    case kEmptyDict: return "EMPTY_DICT";
    case kAppends: return "APPENDS";
    case kGet: return "GET";
    case kBinGet: return "BINGET";
    case kInst: return "INST";
    case kLongBinGet: return "LONG_BINGET";
    case kList: return "LIST";
    case kEmptyList: return "EMPTY_LIST";
    case kObj: return "OBJ";
    case kPut: return "PUT";
    case kBinPut: return "BINPUT";
    case kLongBinPut: return "LONG_BINPUT";
    case kSetItem: return "SETITEM";
    case kTuple: return "TUPLE";
    case kEmptyTuple: return "EMPTY_TUPLE";
    case kSetItems: return "SETITEMS";
    case kBinFloat: return "BINFLOAT";
    case kProto: return "PROTO";
    case kNewObj: return "NEWOBJ";
    case kExt1: return "EXT1";
    case kExt2: return "EXT2";
    case kExt4: return "EXT4";
    case kTuple1: return "TUPLE1";
    case kTuple2: return "TUPLE2";
    case kTuple3: return "TUPLE3";
    case kNewTrue: return "NEWTRUE";
    case kNewFalse: return "NEWFALSE";
    case kLong1: return "LONG1";
    case kLong4: return "LONG4";
    case kBinBytes: return "BINBYTES";
    case kShortBinBytes: return "SHORT_BINBYTES";
    case kShortBinUnicode: return "SHORT_BINUNICODE";
    case kBinUnicode8: return "BINUNICODE8";
    case kBinBytes8: return "BINBYTES8";
    case kEmptySet: return "EMPTY_SET";
    case kAddItems: return "ADDITEMS";
    case kFrozenSet: return "FROZENSET";
    case kNewObjEx: return "NEWOBJ_EX";
    case kStackGlobal: return "STACK_GLOBAL";
    case kMemoize: return "MEMOIZE";
    case kFrame: return "FRAME";
    case kByteArray8: return "BYTEARRAY8";
    case kNextBuffer: return "NEXT_BUFFER";
    case kReadonlyBuffer: return "READONLY_BUFFER";
    default: return "?";
  }
}

// ---------------------------------------------------------------------------------------------------------
// Text helpers

void AppendUtf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out.push_back(static_cast<char>(c));
  } else if (c < 0x800) {
    out.push_back(static_cast<char>(0xc0 | (c >> 6)));
    out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
  } else if (c < 0x10000) {
    out.push_back(static_cast<char>(0xe0 | (c >> 12)));
    out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
    out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
  } else {
    out.push_back(static_cast<char>(0xf0 | (c >> 18)));
    out.push_back(static_cast<char>(0x80 | ((c >> 12) & 0x3f)));
    out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
    out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
  }
}

// Decodes UTF-8 (surrogates allowed, as Python's 'surrogatepass'); false on malformed input.
bool DecodeUtf8(std::string_view s, std::vector<char32_t>& out) {
  out.clear();
  size_t i = 0;
  while (i < s.size()) {
    const uint8_t c = static_cast<uint8_t>(s[i]);
    int n = 0;
    char32_t cp = 0;
    if (c < 0x80) {
      cp = c;
    } else if ((c & 0xe0) == 0xc0) {
      n = 1;
      cp = c & 0x1f;
    } else if ((c & 0xf0) == 0xe0) {
      n = 2;
      cp = c & 0x0f;
    } else if ((c & 0xf8) == 0xf0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (n > 0 && i + static_cast<size_t>(n) >= s.size()) return false;
    for (int k = 1; k <= n; ++k) {
      const uint8_t cc = static_cast<uint8_t>(s[i + k]);
      if ((cc & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3f);
    }
    if (cp > 0x10ffff) return false;
    out.push_back(cp);
    i += n + 1;
  }
  return true;
}

std::string Latin1ToUtf8(std::string_view b) {
  std::string out;
  out.reserve(b.size());
  for (char c : b) AppendUtf8(out, static_cast<uint8_t>(c));
  return out;
}

// str -> bytes with the latin-1 codec; nullopt when a character is above U+00FF or the text is not UTF-8.
std::optional<std::string> Utf8ToLatin1(std::string_view s) {
  std::vector<char32_t> cps;
  if (!DecodeUtf8(s, cps)) return std::nullopt;
  std::string out;
  out.reserve(cps.size());
  for (char32_t c : cps) {
    if (c > 0xff) return std::nullopt;
    out.push_back(static_cast<char>(c));
  }
  return out;
}

bool IsAscii(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return static_cast<uint8_t>(c) < 0x80; });
}

std::string Printable(std::string_view s, size_t max = 60) {
  std::string out;
  for (char c : s.substr(0, max)) {
    const uint8_t u = static_cast<uint8_t>(c);
    if (u >= 0x20 && u < 0x7f && c != '\\') out.push_back(c);
    else out += fmt::format("\\x{:02x}", u);
  }
  if (s.size() > max) out += "...";
  return out;
}

// ---------------------------------------------------------------------------------------------------------
// Element access

template <typename T>
T LoadScalar(const char* p, bool swap) {
  T v;
  if (!swap) {
    std::memcpy(&v, p, sizeof(T));
  } else {
    char tmp[sizeof(T)];
    for (size_t k = 0; k < sizeof(T); ++k) tmp[k] = p[sizeof(T) - 1 - k];
    std::memcpy(&v, tmp, sizeof(T));
  }
  return v;
}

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

enum class Num { kFloat, kSigned, kUnsigned, kBool, kNone };

Num NumClass(const DtypeInfo& t) {
  switch (t.kind) {
    case 'f': return (t.itemsize == 2 || t.itemsize == 4 || t.itemsize == 8) ? Num::kFloat : Num::kNone;
    case 'i': return (t.itemsize == 1 || t.itemsize == 2 || t.itemsize == 4 || t.itemsize == 8) ? Num::kSigned : Num::kNone;
    case 'u': return (t.itemsize == 1 || t.itemsize == 2 || t.itemsize == 4 || t.itemsize == 8) ? Num::kUnsigned : Num::kNone;
    case 'b': return t.itemsize == 1 ? Num::kBool : Num::kNone;
    default: return Num::kNone;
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

// Python's hash/equality for dict keys and set items, as a canonical string; nullopt for values that are
// unhashable or compared by identity (no de-duplication then).
std::optional<std::string> HashKey(const Value& v, int depth = 0) {
  if (depth > 64) return std::nullopt;
  switch (v.kind) {
    case Kind::kNone: return std::string("N");
    case Kind::kBool: return std::string(v.b ? "i1" : "i0");
    case Kind::kInt: return "i" + std::to_string(v.i);
    case Kind::kFloat:
      if (std::isnan(v.f)) return std::nullopt;
      if (std::floor(v.f) == v.f && std::fabs(v.f) < 9.2e18) return "i" + std::to_string(static_cast<int64_t>(v.f));
      return fmt::format("f{}", v.f);
    case Kind::kStr: return "s" + v.s;
    case Kind::kBytes: return "b" + v.s;
    case Kind::kGlobal: return "g" + v.s;
    case Kind::kTuple: {
      std::string k = "t";
      for (const ValuePtr& x : v.items) {
        if (!x) return std::nullopt;
        auto sub = HashKey(*x, depth + 1);
        if (!sub) return std::nullopt;
        k += std::to_string(sub->size()) + ":" + *sub;
      }
      return k;
    }
    case Kind::kNdArray:
      if (v.array.shape.empty() && !v.array.is_object()) {
        try {
          const double d = v.array.ToDoubles("key")[0];
          Value tmp;
          tmp.kind = Kind::kFloat;
          tmp.f = d;
          return HashKey(tmp, depth + 1);
        } catch (const std::exception&) {
          return std::nullopt;
        }
      }
      return std::nullopt;
    default: return std::nullopt;
  }
}

std::string Describe(const Value& v) {
  if (v.kind == Kind::kObject) return fmt::format("object {}.{}", v.object.module, v.object.name);
  if (v.kind == Kind::kGlobal) return fmt::format("global {}", v.s);
  if (v.kind == Kind::kNdArray) return fmt::format("ndarray {} {}", v.array.dtype, v.array.shape);
  return KindName(v.kind);
}

// Canonical dispatch names: numpy 2 moved numpy.core to numpy._core; Python 2 names (fix_imports).
std::string Canonical(const std::string& g) {
  auto starts = [&](std::string_view p) { return g.compare(0, p.size(), p) == 0; };
  if (starts("numpy._core.")) return "numpy.core." + g.substr(12);
  if (starts("__builtin__.")) return "builtins." + g.substr(12);
  if (starts("copy_reg.")) return "copyreg." + g.substr(9);
  return g;
}

const std::set<std::string>& AllowedGlobals() {
  static const std::set<std::string> s = {
      "numpy.core.multiarray._reconstruct", "numpy.ndarray", "numpy.dtype", "numpy.core.multiarray.scalar",
      "numpy.core.numeric._frombuffer", "_codecs.encode", "collections.OrderedDict", "builtins.set",
      "builtins.frozenset", "builtins.bytes", "builtins.bytearray", "builtins.object", "copyreg._reconstructor",
      "torch._utils._rebuild_tensor_v2", "torch._tensor._rebuild_from_type_v2", "torch._utils._rebuild_parameter",
      "torch._utils._rebuild_parameter_with_state", "torch.Tensor", "torch.nn.parameter.Parameter",
      "torch.FloatStorage", "torch.DoubleStorage", "torch.HalfStorage", "torch.BFloat16Storage",
      "torch.LongStorage", "torch.IntStorage", "torch.ShortStorage", "torch.CharStorage", "torch.ByteStorage",
      "torch.BoolStorage"};
  return s;
}

const std::set<std::string>& DataClasses() {
  static const std::set<std::string> s = {"sklearn.decomposition._pca.PCA", "sklearn.decomposition.pca.PCA"};
  return s;
}

bool IsDtypeObject(const Value& v) {
  return v.kind == Kind::kObject && v.object.name == "dtype" && v.object.module == "numpy";
}

// numpy.dtype(...) + BUILD state -> descr string ("<f4", "|b1", "<U5", "|O").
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

// ---------------------------------------------------------------------------------------------------------
// The unpickler

class Unpickler {
 public:
  Unpickler(std::string_view data, const UnpickleOptions& opt)
      : data_(data), opt_(opt), source_(opt.source.empty() ? "<pickle>" : opt.source) {}

  ValuePtr Run() {
    while (true) {
      op_pos_ = pos_;
      if (pos_ >= data_.size()) {
        op_ = 0;
        Fail("truncated: the pickle ends at byte {} without STOP", data_.size());
      }
      op_ = static_cast<uint8_t>(data_[pos_++]);
      if (op_ == kStop) {
        if (stack_.empty()) Fail("STOP with an empty stack");
        ValuePtr result = stack_.back();
        Finish(result);
        return result;
      }
      Step();
    }
  }

 private:
  template <typename... Args>
  [[noreturn]] void Fail(fmt::format_string<Args...> f, Args&&... args) const {
    ThrowInput("{}: pickle byte {} (opcode {}): {}", source_, op_pos_, OpName(op_),
               fmt::format(f, std::forward<Args>(args)...));
  }

  std::string_view Read(uint64_t n) {
    if (n > data_.size() - pos_) Fail("truncated: needs {} more bytes, only {} left", n, data_.size() - pos_);
    const std::string_view r = data_.substr(pos_, n);
    pos_ += n;
    return r;
  }
  uint64_t ReadLE(int n) {
    const std::string_view b = Read(n);
    uint64_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(b[k]);
    return v;
  }
  std::string_view Line() {
    const size_t nl = data_.find('\n', pos_);
    if (nl == std::string_view::npos) Fail("truncated: no end of line after byte {}", pos_);
    const std::string_view r = data_.substr(pos_, nl - pos_);
    pos_ = nl + 1;
    return r;
  }
  int64_t ParseInt(std::string_view s) {
    std::string_view t = s;
    if (!t.empty() && t.back() == 'L') t.remove_suffix(1);
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    int64_t v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc::result_out_of_range) Fail("integer '{}' does not fit in 64 bits", Printable(s));
    if (ec != std::errc() || p != t.data() + t.size() || t.empty()) Fail("malformed integer '{}'", Printable(s));
    return v;
  }
  uint64_t Length(uint64_t n) {
    if (n > data_.size() - pos_) Fail("truncated: length {} but only {} bytes left", n, data_.size() - pos_);
    return n;
  }

  void Push(ValuePtr v, bool track = true) {
    if (!track) foreign_.insert(v.get());
    else if (HasChildren(v->kind) && !foreign_.count(v.get())) built_.push_back(v);
    stack_.push_back(std::move(v));
  }

 public:
  // Hostile pickles can build reference cycles (a list appended into itself through the memo), which
  // shared_ptr would leak. Once the result is known, cycles reachable from it are refused, and containers
  // the caller cannot reach are emptied so that unreachable cycles are freed too.
  void Finish(const ValuePtr& result) {
    std::unordered_set<const Value*> done;
    if (HasCycle(result.get(), done)) {
      ReleaseAll();
      Fail("self-referential structure (a container that contains itself) is not supported");
    }
    for (const std::weak_ptr<Value>& w : built_)
      if (ValuePtr v = w.lock(); v && !done.count(v.get())) Clear(*v);
    built_.clear();
  }
  // After a failure nothing built here is visible to the caller: empty it all.
  void ReleaseAll() {
    for (const std::weak_ptr<Value>& w : built_)
      if (ValuePtr v = w.lock()) Clear(*v);
    built_.clear();
  }

 private:
  static bool HasChildren(Kind k) {
    return k == Kind::kList || k == Kind::kTuple || k == Kind::kDict || k == Kind::kSet || k == Kind::kNdArray ||
           k == Kind::kObject;
  }
  static void Clear(Value& v) {
    v.items.clear();
    v.dict.clear();
    v.array.objects.clear();
    v.object.args.reset();
    v.object.state.reset();
  }
  // The children that can hold further values (leaves cannot be part of a cycle).
  static void Children(const Value& v, std::vector<const Value*>& out) {
    auto add = [&out](const ValuePtr& x) {
      if (x && HasChildren(x->kind)) out.push_back(x.get());
    };
    for (const ValuePtr& x : v.items) add(x);
    for (const auto& [k, x] : v.dict) {
      add(k);
      add(x);
    }
    for (const ValuePtr& x : v.array.objects) add(x);
    add(v.object.args);
    add(v.object.state);
  }
  // Iterative depth-first search; `done` collects every container reachable from `root`.
  static bool HasCycle(const Value* root, std::unordered_set<const Value*>& done) {
    struct Frame {
      const Value* v;
      std::vector<const Value*> kids;
      size_t next = 0;
    };
    std::unordered_set<const Value*> on_path;
    std::vector<Frame> st;
    auto enter = [&](const Value* v) {
      on_path.insert(v);
      st.push_back(Frame{v, {}, 0});
      Children(*v, st.back().kids);
    };
    enter(root);
    while (!st.empty()) {
      Frame& f = st.back();
      if (f.next < f.kids.size()) {
        const Value* c = f.kids[f.next++];
        if (!c || done.count(c)) continue;
        if (on_path.count(c)) return true;
        enter(c);
      } else {
        on_path.erase(f.v);
        done.insert(f.v);
        st.pop_back();
      }
    }
    return false;
  }
  ValuePtr Pop() {
    if (stack_.empty()) Fail("stack underflow{}", metastack_.empty() ? "" : " (inside a MARK)");
    ValuePtr v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  const ValuePtr& Top() {
    if (stack_.empty()) Fail("stack underflow{}", metastack_.empty() ? "" : " (inside a MARK)");
    return stack_.back();
  }
  std::vector<ValuePtr> PopMark() {
    if (metastack_.empty()) Fail("no MARK on the stack");
    std::vector<ValuePtr> items = std::move(stack_);
    stack_ = std::move(metastack_.back());
    metastack_.pop_back();
    return items;
  }
  const std::string& Str(const ValuePtr& v, std::string_view what) {
    if (v->kind != Kind::kStr) Fail("{} must be a str, got {}", what, Describe(*v));
    return v->s;
  }

  void MemoPut(uint64_t key) { memo_[key] = Top(); }
  void MemoGet(uint64_t key) {
    const auto it = memo_.find(key);
    if (it == memo_.end()) Fail("memo key {} was never stored", key);
    Push(it->second);
  }

  using Index = std::unordered_map<std::string, size_t>;
  Index& IndexFor(const ValuePtr& c) {
    auto [it, fresh] = index_.try_emplace(c);
    if (fresh) {
      if (c->kind == Kind::kDict) {
        for (size_t i = 0; i < c->dict.size(); ++i)
          if (auto k = HashKey(*c->dict[i].first)) it->second.emplace(*k, i);
      } else {
        for (size_t i = 0; i < c->items.size(); ++i)
          if (auto k = HashKey(*c->items[i])) it->second.emplace(*k, i);
      }
    }
    return it->second;
  }
  void DictSet(const ValuePtr& d, ValuePtr key, ValuePtr value) {
    if (d->kind != Kind::kDict) Fail("setting an item on a {}", Describe(*d));
    Index& idx = IndexFor(d);
    if (auto k = HashKey(*key)) {
      const auto [it, fresh] = idx.emplace(*k, d->dict.size());
      if (!fresh) {
        d->dict[it->second].second = std::move(value);
        return;
      }
    }
    d->dict.emplace_back(std::move(key), std::move(value));
  }
  void SetAdd(const ValuePtr& s, ValuePtr item) {
    if (s->kind != Kind::kSet) Fail("adding items to a {}", Describe(*s));
    Index& idx = IndexFor(s);
    if (auto k = HashKey(*item)) {
      if (!idx.emplace(*k, s->items.size()).second) return;
    }
    s->items.push_back(std::move(item));
  }
  ValuePtr MakeSet(const std::vector<ValuePtr>& items) {
    ValuePtr s = Value::Set({});
    for (const ValuePtr& x : items) SetAdd(s, x);
    return s;
  }
  ValuePtr MakeDict(std::vector<ValuePtr> items) {
    if (items.size() % 2) Fail("odd number of items ({}) for a dict", items.size());
    ValuePtr d = Value::Dict({});
    for (size_t i = 0; i < items.size(); i += 2) DictSet(d, std::move(items[i]), std::move(items[i + 1]));
    return d;
  }

  bool IsDataClass(const std::string& g) const {
    return DataClasses().count(g) ||
           std::find(opt_.extra_classes.begin(), opt_.extra_classes.end(), g) != opt_.extra_classes.end();
  }
  ValuePtr ResolveGlobal(const std::string& module, const std::string& name) {
    const std::string full = module + "." + name;
    const std::string canon = Canonical(full);
    if (!AllowedGlobals().count(canon) && !IsDataClass(full) && !IsDataClass(canon))
      Fail("global '{}' is not allowed: the restricted unpickler builds plain data only (numpy arrays, torch "
           "tensors, sklearn PCA) and never imports or calls anything else",
           Printable(full, 200));
    return Value::Global(module, name);
  }

  // ---- emulated callables --------------------------------------------------------------------------------

  const ValuePtr& Arg(const std::vector<ValuePtr>& a, size_t i, const std::string& fn) {
    if (i >= a.size()) Fail("{}() called with {} arguments, needs at least {}", fn, a.size(), i + 1);
    return a[i];
  }
  std::vector<int64_t> Shape(const ValuePtr& v, const std::string& what) {
    if (v->kind == Kind::kInt) return {v->i};
    if (v->kind != Kind::kTuple && v->kind != Kind::kList) Fail("{}: shape must be a tuple, got {}", what, Describe(*v));
    std::vector<int64_t> s;
    for (const ValuePtr& d : v->items) {
      if (d->kind != Kind::kInt && d->kind != Kind::kBool) Fail("{}: shape entry is a {}", what, Describe(*d));
      if (d->i < 0) Fail("{}: negative dimension {}", what, d->i);
      s.push_back(d->i);
    }
    return s;
  }
  std::string RawBytes(const ValuePtr& v, const std::string& what) {
    if (v->kind == Kind::kBytes) return v->s;
    if (v->kind == Kind::kStr) {  // Python 2 str data, or a latin-1 text
      auto b = Utf8ToLatin1(v->s);
      if (!b) Fail("{}: str data is not latin-1", what);
      return *b;
    }
    Fail("{}: expected bytes, got {}", what, Describe(*v));
  }
  std::string Descr(const ValuePtr& dt, const std::string& what) {
    try {
      return DescrOfDtype(*dt, what);
    } catch (const InputError& e) {
      Fail("{}", e.what());
    }
  }
  void Validate(const NdArray& a, const std::string& what) {
    try {
      a.CheckConsistent(what);
    } catch (const InputError& e) {
      Fail("{}", e.what());
    }
  }

  ValuePtr ToBytes(const std::vector<ValuePtr>& a, const std::string& fn) {
    if (a.empty()) return Value::Bytes("");
    const Value& x = *a[0];
    if (x.kind == Kind::kBytes) return Value::Bytes(x.s);
    if (x.kind == Kind::kStr) {
      const std::string enc = a.size() > 1 && a[1]->kind == Kind::kStr ? a[1]->s : "";
      return Encode(x.s, enc, fn);
    }
    if (x.kind == Kind::kList || x.kind == Kind::kTuple) {
      std::string b;
      for (const ValuePtr& e : x.items) {
        if (e->kind != Kind::kInt || e->i < 0 || e->i > 255) Fail("{}(): element is not a byte value", fn);
        b.push_back(static_cast<char>(e->i));
      }
      return Value::Bytes(b);
    }
    Fail("{}() of a {} is not supported", fn, Describe(x));
  }
  ValuePtr Encode(const std::string& s, std::string enc, const std::string& fn) {
    std::transform(enc.begin(), enc.end(), enc.begin(), [](char c) { return static_cast<char>(std::tolower(c)); });
    std::replace(enc.begin(), enc.end(), '_', '-');
    if (enc == "latin1" || enc == "latin-1" || enc == "iso-8859-1" || enc == "iso8859-1" || enc == "l1") {
      auto b = Utf8ToLatin1(s);
      if (!b) Fail("{}(): text has characters outside latin-1", fn);
      return Value::Bytes(*b);
    }
    if (enc.empty() || enc == "utf-8" || enc == "utf8") return Value::Bytes(s);
    Fail("{}(): encoding '{}' is not supported (latin1 or utf-8)", fn, Printable(enc));
  }

  ValuePtr NewDataObject(const Value& cls, ValuePtr args) {
    Object o;
    o.module = cls.object.module;
    o.name = cls.object.name;
    o.args = std::move(args);
    return Value::MakeObject(std::move(o));
  }

  ValuePtr Call(const ValuePtr& fn, const ValuePtr& args) {
    if (fn->kind != Kind::kGlobal) Fail("REDUCE on a {} (only allowed globals can be called)", Describe(*fn));
    if (args->kind != Kind::kTuple) Fail("REDUCE arguments of {} are a {}, expected a tuple", fn->s, Describe(*args));
    const std::string g = Canonical(fn->s);
    const std::vector<ValuePtr>& a = args->items;
    if (g == "numpy.core.multiarray._reconstruct") {
      const ValuePtr& cls = Arg(a, 0, g);
      if (cls->kind != Kind::kGlobal || Canonical(cls->s) != "numpy.ndarray")
        Fail("_reconstruct of {} (only numpy.ndarray is supported)", Describe(*cls));
      NdArray arr;
      arr.shape = {0};
      return Value::Array(std::move(arr));
    }
    if (g == "numpy.dtype") {
      const ValuePtr& name = Arg(a, 0, g);
      if (name->kind != Kind::kStr && name->kind != Kind::kBytes) Fail("numpy.dtype({}) is not supported", Describe(*name));
      Object o;
      o.module = "numpy";
      o.name = "dtype";
      o.args = args;
      return Value::MakeObject(std::move(o));
    }
    if (g == "numpy.core.multiarray.scalar") {
      NdArray arr;
      arr.dtype = Descr(Arg(a, 0, g), "numpy scalar");
      if (arr.is_object()) {
        arr.objects.push_back(Arg(a, 1, g));
      } else {
        arr.data = RawBytes(Arg(a, 1, g), "numpy scalar");
      }
      Validate(arr, "numpy scalar");
      return Value::Array(std::move(arr));
    }
    if (g == "numpy.core.numeric._frombuffer") {
      NdArray arr;
      arr.data = RawBytes(Arg(a, 0, g), "_frombuffer");
      arr.dtype = Descr(Arg(a, 1, g), "_frombuffer");
      if (arr.is_object()) Fail("_frombuffer with an object dtype");
      arr.shape = Shape(Arg(a, 2, g), "_frombuffer");
      if (a.size() > 3) {
        if (a[3]->kind != Kind::kStr || (a[3]->s != "C" && a[3]->s != "F" && a[3]->s != "A" && a[3]->s != "K"))
          Fail("_frombuffer order must be 'C' or 'F'");
        arr.fortran_order = a[3]->s == "F";
      }
      Validate(arr, "_frombuffer");
      return Value::Array(std::move(arr));
    }
    if (g == "_codecs.encode") {
      const ValuePtr& s = Arg(a, 0, g);
      if (s->kind != Kind::kStr) Fail("_codecs.encode of a {}", Describe(*s));
      std::string enc = "utf-8";
      if (a.size() > 1) enc = Str(a[1], "_codecs.encode encoding");
      return Encode(s->s, enc, g);
    }
    if (g == "collections.OrderedDict") {
      if (a.empty()) return Value::Dict({});
      const ValuePtr& src = a[0];
      if (src->kind == Kind::kDict) return Value::Dict(src->dict);
      if (src->kind != Kind::kList && src->kind != Kind::kTuple) Fail("OrderedDict({}) is not supported", Describe(*src));
      std::vector<ValuePtr> flat;
      for (const ValuePtr& p : src->items) {
        if ((p->kind != Kind::kTuple && p->kind != Kind::kList) || p->items.size() != 2)
          Fail("OrderedDict item is not a (key, value) pair");
        flat.push_back(p->items[0]);
        flat.push_back(p->items[1]);
      }
      return MakeDict(std::move(flat));
    }
    if (g == "builtins.set" || g == "builtins.frozenset") {
      if (a.empty()) return Value::Set({});
      const ValuePtr& src = a[0];
      if (src->kind != Kind::kList && src->kind != Kind::kTuple && src->kind != Kind::kSet)
        Fail("{}({}) is not supported", g, Describe(*src));
      return MakeSet(src->items);
    }
    if (g == "builtins.bytes" || g == "builtins.bytearray") return ToBytes(a, g);
    if (g == "copyreg._reconstructor") {
      const ValuePtr& cls = Arg(a, 0, g);
      const ValuePtr& base = Arg(a, 1, g);
      if (cls->kind != Kind::kGlobal || !(IsDataClass(cls->s) || IsDataClass(Canonical(cls->s))))
        Fail("copyreg._reconstructor of {} (only data classes such as sklearn PCA)", Describe(*cls));
      if (base->kind != Kind::kGlobal || Canonical(base->s) != "builtins.object")
        Fail("copyreg._reconstructor with base {} (only object)", Describe(*base));
      if (a.size() > 2 && a[2]->kind != Kind::kNone) Fail("copyreg._reconstructor with a base state is not supported");
      return NewDataObject(*cls, nullptr);
    }
    if (g == "torch._utils._rebuild_tensor_v2") {
      if (a.size() < 4) Fail("_rebuild_tensor_v2 with {} arguments (needs storage, offset, size, stride)", a.size());
      Object o;
      o.module = "torch";
      o.name = "Tensor";
      o.args = args;
      return Value::MakeObject(std::move(o));
    }
    if (g == "torch._tensor._rebuild_from_type_v2") {
      const ValuePtr& func = Arg(a, 0, g);
      const ValuePtr& inner = Arg(a, 2, g);
      if (++call_depth_ > 8) Fail("nested _rebuild_from_type_v2 calls");
      ValuePtr r = Call(func, inner);
      --call_depth_;
      return r;
    }
    if (g == "torch._utils._rebuild_parameter" || g == "torch._utils._rebuild_parameter_with_state")
      return Arg(a, 0, g);
    Fail("calling '{}' is not supported (allowed only as an argument)", fn->s);
  }

  void Build(const ValuePtr& inst, const ValuePtr& state) {
    if (inst->kind == Kind::kNdArray) return BuildArray(inst->array, *state);
    if (IsDtypeObject(*inst)) {
      inst->object.state = state;
      return;
    }
    if (inst->kind == Kind::kObject) {
      Object& o = inst->object;
      auto merge = [&](const ValuePtr& d) {
        if (!d || d->kind == Kind::kNone) return;
        if (d->kind != Kind::kDict) Fail("BUILD state of {}.{} is a {}, expected a dict", o.module, o.name, Describe(*d));
        if (!o.state) o.state = Value::Dict({});
        for (const auto& [k, v] : d->dict) DictSet(o.state, k, v);
      };
      if (state->kind == Kind::kTuple && state->items.size() == 2) {
        merge(state->items[0]);
        merge(state->items[1]);
      } else if (state->kind == Kind::kDict || state->kind == Kind::kNone) {
        merge(state);
      } else if (!o.state) {
        o.state = state;
      } else {
        Fail("second BUILD state for {}.{}", o.module, o.name);
      }
      return;
    }
    Fail("BUILD on a {} is not supported", Describe(*inst));
  }

  // numpy.ndarray.__setstate__: (version, shape, dtype, is_fortran, data) or without the version.
  void BuildArray(NdArray& arr, const Value& st) {
    if (st.kind != Kind::kTuple || (st.items.size() != 5 && st.items.size() != 4))
      Fail("ndarray state is {} (expected a tuple of 4 or 5)", Describe(st));
    const size_t o = st.items.size() == 5 ? 1 : 0;
    arr.shape = Shape(st.items[o], "ndarray state");
    arr.dtype = Descr(st.items[o + 1], "ndarray state");
    const Value& f = *st.items[o + 2];
    if (f.kind != Kind::kBool && f.kind != Kind::kInt) Fail("ndarray is_fortran is a {}", Describe(f));
    arr.fortran_order = f.kind == Kind::kBool ? f.b : f.i != 0;
    const ValuePtr& data = st.items[o + 3];
    arr.data.clear();
    arr.objects.clear();
    if (arr.is_object()) {
      if (data->kind != Kind::kList && data->kind != Kind::kTuple)
        Fail("object ndarray data is a {}, expected a list", Describe(*data));
      arr.objects = data->items;
    } else {
      arr.data = RawBytes(data, "ndarray data");
    }
    Validate(arr, "ndarray state");
  }

  ValuePtr NewObj(const ValuePtr& cls, const ValuePtr& args, const char* how) {
    if (cls->kind != Kind::kGlobal) Fail("{} of a {} (expected a class)", how, Describe(*cls));
    const std::string g = Canonical(cls->s);
    if (IsDataClass(cls->s) || IsDataClass(g)) return NewDataObject(*cls, args);
    const bool no_args = args->kind == Kind::kTuple && args->items.empty();
    if (g == "collections.OrderedDict" && no_args) return Value::Dict({});
    if ((g == "builtins.set" || g == "builtins.frozenset") && no_args) return Value::Set({});
    Fail("{} of '{}' is not supported", how, cls->s);
  }

  ValuePtr Persistent(ValuePtr pid) {
    if (!opt_.persistent_load)
      Fail("persistent id {} but no persistent_load was given (a torch.save archive member read as a plain pickle?)",
           Describe(*pid));
    try {
      ValuePtr r = opt_.persistent_load(pid);
      if (!r) Fail("persistent_load returned nothing");
      return r;
    } catch (const InputError& e) {
      Fail("persistent_load: {}", e.what());
    }
  }

  static std::string DecodeEscapes(std::string_view s) {  // Python repr escapes (protocol 0 STRING)
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] != '\\' || i + 1 == s.size()) {
        out.push_back(s[i]);
        continue;
      }
      const char c = s[++i];
      switch (c) {
        case 'n': out.push_back('\n'); break;
        case 'r': out.push_back('\r'); break;
        case 't': out.push_back('\t'); break;
        case 'a': out.push_back('\a'); break;
        case 'b': out.push_back('\b'); break;
        case 'f': out.push_back('\f'); break;
        case 'v': out.push_back('\v'); break;
        case '\\': case '\'': case '"': out.push_back(c); break;
        case '\n': break;
        case 'x': {
          int v = 0, n = 0;
          while (n < 2 && i + 1 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1]))) {
            const char h = s[++i];
            v = v * 16 + (std::isdigit(static_cast<unsigned char>(h)) ? h - '0' : (std::tolower(h) - 'a' + 10));
            ++n;
          }
          out.push_back(static_cast<char>(v));
          break;
        }
        default:
          if (c >= '0' && c <= '7') {
            int v = c - '0', n = 1;
            while (n < 3 && i + 1 < s.size() && s[i + 1] >= '0' && s[i + 1] <= '7') {
              v = v * 8 + (s[++i] - '0');
              ++n;
            }
            out.push_back(static_cast<char>(v & 0xff));
          } else {
            out.push_back('\\');
            out.push_back(c);
          }
      }
    }
    return out;
  }

  std::string DecodeRawUnicodeEscape(std::string_view s) {  // protocol 0 UNICODE
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '\\' && i + 1 < s.size() && (s[i + 1] == 'u' || s[i + 1] == 'U')) {
        const size_t n = s[i + 1] == 'u' ? 4 : 8;
        if (i + 2 + n > s.size()) Fail("truncated \\u escape in UNICODE");
        uint32_t cp = 0;
        const auto [p, ec] = std::from_chars(s.data() + i + 2, s.data() + i + 2 + n, cp, 16);
        if (ec != std::errc() || p != s.data() + i + 2 + n || cp > 0x10ffff) Fail("malformed \\u escape in UNICODE");
        AppendUtf8(out, cp);
        i += 1 + n;
      } else {
        AppendUtf8(out, static_cast<uint8_t>(s[i]));
      }
    }
    return out;
  }

  void Step() {
    switch (op_) {
      case kProto: {
        const uint64_t v = ReadLE(1);
        if (v > 5) Fail("unsupported pickle protocol {}", v);
        return;
      }
      case kFrame:
        Length(ReadLE(8));  // frames are transparent; the length must fit in the data
        return;
      case kMark:
        metastack_.push_back(std::move(stack_));
        stack_.clear();
        return;
      case kPop:
        if (!stack_.empty()) stack_.pop_back();
        else PopMark();
        return;
      case kPopMark: PopMark(); return;
      case kDup: Push(Top()); return;
      case kNone: Push(Value::None()); return;
      case kNewTrue: Push(Value::Bool(true)); return;
      case kNewFalse: Push(Value::Bool(false)); return;
      case kBinInt1: Push(Value::Int(static_cast<int64_t>(ReadLE(1)))); return;
      case kBinInt2: Push(Value::Int(static_cast<int64_t>(ReadLE(2)))); return;
      case kBinInt: Push(Value::Int(static_cast<int32_t>(static_cast<uint32_t>(ReadLE(4))))); return;
      case kInt: {
        const std::string_view l = Line();
        if (l == "00") Push(Value::Bool(false));
        else if (l == "01") Push(Value::Bool(true));
        else Push(Value::Int(ParseInt(l)));
        return;
      }
      case kLong: Push(Value::Int(ParseInt(Line()))); return;
      case kLong1:
      case kLong4: {
        uint64_t n = op_ == kLong1 ? ReadLE(1) : ReadLE(4);
        if (op_ == kLong4 && n > 0x7fffffffu) Fail("negative LONG4 length");
        const std::string_view b = Read(Length(n));
        if (b.empty()) {
          Push(Value::Int(0));
          return;
        }
        const bool neg = static_cast<uint8_t>(b.back()) & 0x80;
        // Bytes beyond the 8th must be pure sign extension, and so must bit 63.
        for (size_t k = 8; k < b.size(); ++k)
          if (static_cast<uint8_t>(b[k]) != (neg ? 0xff : 0x00))
            Fail("integer of {} bytes does not fit in 64 bits (values beyond int64 are refused)", b.size());
        uint64_t v = neg ? ~uint64_t{0} : 0;
        for (size_t k = std::min<size_t>(b.size(), 8); k-- > 0;) v = (v << 8) | static_cast<uint8_t>(b[k]);
        if (b.size() >= 8 && ((v >> 63) != 0) != neg)
          Fail("integer of {} bytes does not fit in 64 bits (values beyond int64 are refused)", b.size());
        Push(Value::Int(static_cast<int64_t>(v)));
        return;
      }
      case kBinFloat: {
        const uint64_t bits = [&] {
          const std::string_view b = Read(8);
          uint64_t v = 0;
          for (int k = 0; k < 8; ++k) v = (v << 8) | static_cast<uint8_t>(b[k]);
          return v;
        }();
        Push(Value::Float(std::bit_cast<double>(bits)));
        return;
      }
      case kFloat: {
        const std::string_view l = Line();
        double d = 0;
        const auto [p, ec] = std::from_chars(l.data(), l.data() + l.size(), d);
        if (ec != std::errc() || p != l.data() + l.size()) Fail("malformed float '{}'", Printable(l));
        Push(Value::Float(d));
        return;
      }
      case kBinUnicode: Push(Value::Str(std::string(Read(Length(ReadLE(4)))))); return;
      case kShortBinUnicode: Push(Value::Str(std::string(Read(ReadLE(1))))); return;
      case kBinUnicode8: Push(Value::Str(std::string(Read(Length(ReadLE(8)))))); return;
      case kUnicode: Push(Value::Str(DecodeRawUnicodeEscape(Line()))); return;
      case kBinBytes: Push(Value::Bytes(std::string(Read(Length(ReadLE(4)))))); return;
      case kShortBinBytes: Push(Value::Bytes(std::string(Read(ReadLE(1))))); return;
      case kBinBytes8:
      case kByteArray8: Push(Value::Bytes(std::string(Read(Length(ReadLE(8)))))); return;
      case kString:
      case kBinString:
      case kShortBinString: {
        std::string raw;
        if (op_ == kString) {
          std::string_view l = Line();
          if (l.size() < 2 || (l.front() != '\'' && l.front() != '"') || l.back() != l.front())
            Fail("STRING argument is not quoted");
          raw = DecodeEscapes(l.substr(1, l.size() - 2));
        } else {
          const uint64_t n = op_ == kBinString ? ReadLE(4) : ReadLE(1);
          if (op_ == kBinString && n > 0x7fffffffu) Fail("negative BINSTRING length");
          raw = std::string(Read(Length(n)));
        }
        // Python 2 str: text when ASCII (Python 3's default decoding), otherwise kept as bytes.
        Push(IsAscii(raw) ? Value::Str(std::move(raw)) : Value::Bytes(std::move(raw)));
        return;
      }
      case kEmptyTuple: Push(Value::Tuple({})); return;
      case kTuple: Push(Value::Tuple(PopMark())); return;
      case kTuple1:
      case kTuple2:
      case kTuple3: {
        const size_t n = op_ - kTuple1 + 1;
        if (stack_.size() < n) Fail("stack underflow: TUPLE{} needs {} items, {} on the stack", n, n, stack_.size());
        std::vector<ValuePtr> items(std::make_move_iterator(stack_.end() - n), std::make_move_iterator(stack_.end()));
        stack_.resize(stack_.size() - n);
        Push(Value::Tuple(std::move(items)));
        return;
      }
      case kEmptyList: Push(Value::List({})); return;
      case kList: Push(Value::List(PopMark())); return;
      case kAppend: {
        ValuePtr v = Pop();
        const ValuePtr& l = Top();
        if (l->kind != Kind::kList) Fail("APPEND to a {}", Describe(*l));
        l->items.push_back(std::move(v));
        return;
      }
      case kAppends: {
        std::vector<ValuePtr> items = PopMark();
        const ValuePtr& l = Top();
        if (l->kind != Kind::kList) Fail("APPENDS to a {}", Describe(*l));
        l->items.insert(l->items.end(), std::make_move_iterator(items.begin()), std::make_move_iterator(items.end()));
        return;
      }
      case kEmptyDict: Push(Value::Dict({})); return;
      case kDict: Push(MakeDict(PopMark())); return;
      case kSetItem: {
        ValuePtr v = Pop();
        ValuePtr k = Pop();
        DictSet(Top(), std::move(k), std::move(v));
        return;
      }
      case kSetItems: {
        std::vector<ValuePtr> items = PopMark();
        if (items.size() % 2) Fail("odd number of items ({}) for SETITEMS", items.size());
        const ValuePtr d = Top();
        for (size_t i = 0; i < items.size(); i += 2) DictSet(d, std::move(items[i]), std::move(items[i + 1]));
        return;
      }
      case kEmptySet: Push(Value::Set({})); return;
      case kAddItems: {
        std::vector<ValuePtr> items = PopMark();
        const ValuePtr s = Top();
        for (ValuePtr& x : items) SetAdd(s, std::move(x));
        return;
      }
      case kFrozenSet: Push(MakeSet(PopMark())); return;
      case kPut: {
        const int64_t k = ParseInt(Line());
        if (k < 0) Fail("negative memo key {}", k);
        MemoPut(static_cast<uint64_t>(k));
        return;
      }
      case kBinPut: MemoPut(ReadLE(1)); return;
      case kLongBinPut: MemoPut(ReadLE(4)); return;
      case kMemoize: MemoPut(memo_.size()); return;
      case kGet: {
        const int64_t k = ParseInt(Line());
        if (k < 0) Fail("negative memo key {}", k);
        MemoGet(static_cast<uint64_t>(k));
        return;
      }
      case kBinGet: MemoGet(ReadLE(1)); return;
      case kLongBinGet: MemoGet(ReadLE(4)); return;
      case kGlobal: {
        const std::string module(Line());
        const std::string name(Line());
        Push(ResolveGlobal(module, name));
        return;
      }
      case kStackGlobal: {
        ValuePtr name = Pop();
        ValuePtr module = Pop();
        Push(ResolveGlobal(Str(module, "STACK_GLOBAL module"), Str(name, "STACK_GLOBAL name")));
        return;
      }
      case kReduce: {
        ValuePtr args = Pop();
        ValuePtr fn = Pop();
        Push(Call(fn, args));
        return;
      }
      case kBuild: {
        ValuePtr state = Pop();
        Build(Top(), state);
        return;
      }
      case kNewObj: {
        ValuePtr args = Pop();
        ValuePtr cls = Pop();
        if (args->kind != Kind::kTuple) Fail("NEWOBJ arguments are a {}", Describe(*args));
        Push(NewObj(cls, args, "NEWOBJ"));
        return;
      }
      case kNewObjEx: {
        ValuePtr kwargs = Pop();
        ValuePtr args = Pop();
        ValuePtr cls = Pop();
        if (args->kind != Kind::kTuple) Fail("NEWOBJ_EX arguments are a {}", Describe(*args));
        if (kwargs->kind != Kind::kDict || !kwargs->dict.empty()) Fail("NEWOBJ_EX with keyword arguments is not supported");
        Push(NewObj(cls, args, "NEWOBJ_EX"));
        return;
      }
      case kInst: {
        const std::string module(Line());
        const std::string name(Line());
        ValuePtr cls = ResolveGlobal(module, name);
        ValuePtr args = Value::Tuple(PopMark());
        Push(NewObj(cls, args, "INST"));
        return;
      }
      case kObj: {
        std::vector<ValuePtr> items = PopMark();
        if (items.empty()) Fail("OBJ without a class");
        ValuePtr cls = items[0];
        ValuePtr args = Value::Tuple(std::vector<ValuePtr>(items.begin() + 1, items.end()));
        Push(NewObj(cls, args, "OBJ"));
        return;
      }
      // Persistent objects belong to the caller: not emptied on failure.
      case kPersId: Push(Persistent(Value::Str(std::string(Line()))), false); return;
      case kBinPersId: Push(Persistent(Pop()), false); return;
      case kExt1:
      case kExt2:
      case kExt4: Fail("extension registry codes (copyreg.add_extension) are not supported");
      case kNextBuffer:
      case kReadonlyBuffer:
        Fail("out-of-band buffers (protocol 5 buffer_callback) are not supported; pickle the data in-band");
      default: Fail("unknown opcode 0x{:02x}", op_);
    }
  }

  std::string_view data_;
  const UnpickleOptions& opt_;
  std::string source_;
  size_t pos_ = 0, op_pos_ = 0;
  uint8_t op_ = 0;
  int call_depth_ = 0;
  std::vector<ValuePtr> stack_;
  std::vector<std::vector<ValuePtr>> metastack_;
  std::unordered_map<uint64_t, ValuePtr> memo_;
  std::unordered_map<ValuePtr, Index> index_;
  std::vector<std::weak_ptr<Value>> built_;      // containers created here (see Finish)
  std::unordered_set<const Value*> foreign_;     // persistent_load results (the caller's)
};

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

// -----------------------------------------------------------------------------------------------------------
// Values

std::string KindName(Kind k) {
  switch (k) {
    case Kind::kNone: return "None";
    case Kind::kBool: return "bool";
    case Kind::kInt: return "int";
    case Kind::kFloat: return "float";
    case Kind::kStr: return "str";
    case Kind::kBytes: return "bytes";
    case Kind::kList: return "list";
    case Kind::kTuple: return "tuple";
    case Kind::kDict: return "dict";
    case Kind::kSet: return "set";
    case Kind::kNdArray: return "ndarray";
    case Kind::kObject: return "object";
    case Kind::kGlobal: return "global";
  }
  return "?";
}

Value::~Value() {
  // Move children out and release them from a work list: destroying a Value never recurses more than one
  // level, however deep the structure.
  std::vector<ValuePtr> pending;
  auto take = [&pending](Value& v) {
    for (ValuePtr& x : v.items)
      if (x) pending.push_back(std::move(x));
    v.items.clear();
    for (auto& [k, x] : v.dict) {
      if (k) pending.push_back(std::move(k));
      if (x) pending.push_back(std::move(x));
    }
    v.dict.clear();
    for (ValuePtr& x : v.array.objects)
      if (x) pending.push_back(std::move(x));
    v.array.objects.clear();
    if (v.object.args) pending.push_back(std::move(v.object.args));
    if (v.object.state) pending.push_back(std::move(v.object.state));
  };
  take(*this);
  while (!pending.empty()) {
    ValuePtr p = std::move(pending.back());
    pending.pop_back();
    if (p.use_count() == 1) take(*p);
  }
}

int64_t Value::AsInt(std::string_view what) const {
  if (kind == Kind::kInt) return i;
  if (kind == Kind::kBool) return b ? 1 : 0;
  if (kind == Kind::kNdArray && array.shape.empty() && !array.is_object()) {
    const DtypeInfo t = ParseDescr(array.dtype, what);
    const Num c = NumClass(t);
    if (c == Num::kSigned || c == Num::kUnsigned || c == Num::kBool) return array.ToInt64s(what)[0];
  }
  ThrowInput("{}: expected an int, got {}", what, Describe(*this));
}

double Value::AsDouble(std::string_view what) const {
  if (kind == Kind::kFloat) return f;
  if (kind == Kind::kInt) return static_cast<double>(i);
  if (kind == Kind::kBool) return b ? 1.0 : 0.0;
  if (kind == Kind::kNdArray && array.shape.empty() && !array.is_object() &&
      NumClass(ParseDescr(array.dtype, what)) != Num::kNone)
    return array.ToDoubles(what)[0];
  ThrowInput("{}: expected a number, got {}", what, Describe(*this));
}

const std::string& Value::AsStr(std::string_view what) const {
  if (kind == Kind::kStr) return s;
  ThrowInput("{}: expected a str, got {}", what, Describe(*this));
}

const std::vector<ValuePtr>& Value::AsSeq(std::string_view what) const {
  if (kind == Kind::kList || kind == Kind::kTuple) return items;
  ThrowInput("{}: expected a list or tuple, got {}", what, Describe(*this));
}

const NdArray& Value::AsArray(std::string_view what) const {
  if (kind == Kind::kNdArray) return array;
  ThrowInput("{}: expected a numpy array, got {}", what, Describe(*this));
}

ValuePtr Value::Find(std::string_view key) const {
  if (kind == Kind::kObject) return object.state ? object.state->Find(key) : nullptr;
  if (kind != Kind::kDict) return nullptr;
  for (const auto& [k, v] : dict)
    if (k && k->kind == Kind::kStr && k->s == key) return v;
  return nullptr;
}

ValuePtr Value::Get(std::string_view key, std::string_view what) const {
  if (kind != Kind::kDict && kind != Kind::kObject)
    ThrowInput("{}: expected a dict with key '{}', got {}", what, key, Describe(*this));
  ValuePtr v = Find(key);
  if (v) return v;
  std::vector<std::string> keys;
  const Value* d = kind == Kind::kObject ? object.state.get() : this;
  if (d && d->kind == Kind::kDict)
    for (const auto& [k, x] : d->dict) {
      if (keys.size() == 30) {
        keys.push_back("...");
        break;
      }
      keys.push_back(k && k->kind == Kind::kStr ? k->s : (k ? Describe(*k) : "?"));
    }
  ThrowInput("{}: no key '{}' (keys: {})", what, key, fmt::join(keys, ", "));
}

ValuePtr Value::None() { return std::make_shared<Value>(); }
ValuePtr Value::Bool(bool v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kBool;
  p->b = v;
  return p;
}
ValuePtr Value::Int(int64_t v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kInt;
  p->i = v;
  return p;
}
ValuePtr Value::Float(double v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kFloat;
  p->f = v;
  return p;
}
ValuePtr Value::Str(std::string v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kStr;
  p->s = std::move(v);
  return p;
}
ValuePtr Value::Bytes(std::string v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kBytes;
  p->s = std::move(v);
  return p;
}
ValuePtr Value::List(std::vector<ValuePtr> v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kList;
  p->items = std::move(v);
  return p;
}
ValuePtr Value::Tuple(std::vector<ValuePtr> v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kTuple;
  p->items = std::move(v);
  return p;
}
ValuePtr Value::Set(std::vector<ValuePtr> v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kSet;
  p->items = std::move(v);
  return p;
}
ValuePtr Value::Dict(std::vector<std::pair<ValuePtr, ValuePtr>> v) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kDict;
  p->dict = std::move(v);
  return p;
}
ValuePtr Value::Array(NdArray a) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kNdArray;
  p->array = std::move(a);
  return p;
}
ValuePtr Value::Global(std::string module, std::string name) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kGlobal;
  p->s = module + "." + name;
  p->object.module = std::move(module);
  p->object.name = std::move(name);
  return p;
}
ValuePtr Value::MakeObject(Object o) {
  auto p = std::make_shared<Value>();
  p->kind = Kind::kObject;
  p->object = std::move(o);
  return p;
}

ValuePtr Unpickle(std::string_view bytes, const UnpickleOptions& options) {
  Unpickler u(bytes, options);
  try {
    return u.Run();
  } catch (...) {
    u.ReleaseAll();
    throw;
  }
}

ValuePtr LoadPickle(const fs::path& path) {
  UnpickleOptions opt;
  opt.source = path.string();
  return Unpickle(ReadFile(path), opt);
}

// -----------------------------------------------------------------------------------------------------------
// Writer

namespace {
constexpr size_t kFrameTarget = 64 * 1024;  // CPython's _FRAME_SIZE_TARGET
constexpr size_t kBatch = 1000;             // CPython's _BATCHSIZE
constexpr int kMaxDepth = 1000;  // like Python's default recursion limit

std::string LE(uint64_t v, int n) {
  std::string s(n, '\0');
  for (int k = 0; k < n; ++k) s[k] = static_cast<char>((v >> (8 * k)) & 0xff);
  return s;
}
}  // namespace

PickleWriter::PickleWriter(int protocol) : protocol_(protocol) {
  if (protocol < 2 || protocol > 4) ThrowConfig("pickle protocol {} is not supported by the writer (2, 3 or 4)", protocol);
  out_.push_back(static_cast<char>(kProto));
  out_.push_back(static_cast<char>(protocol));
}

void PickleWriter::Emit(uint8_t opcode, std::string_view arg) {
  if (protocol_ >= 4 && frame_start_ == std::string::npos) {
    frame_start_ = out_.size();
    out_.append(9, '\0');  // FRAME + 8-byte length, patched by CloseFrame
  }
  out_.push_back(static_cast<char>(opcode));
  out_.append(arg);
  if (protocol_ >= 4 && out_.size() - frame_start_ - 9 >= kFrameTarget) CloseFrame();
}

void PickleWriter::EmitPayload(uint8_t opcode, std::string_view length, std::string_view payload) {
  if (protocol_ >= 4 && payload.size() >= kFrameTarget) {
    // Like CPython: large payloads go outside frames so the reader can take them without copying.
    CloseFrame();
    out_.push_back(static_cast<char>(opcode));
    out_.append(length);
    out_.append(payload);
    return;
  }
  std::string arg(length);
  arg.append(payload);
  Emit(opcode, arg);
}

void PickleWriter::CloseFrame() {
  if (frame_start_ == std::string::npos) return;
  const size_t n = out_.size() - frame_start_ - 9;
  if (n < 4) {  // CPython's _FRAME_SIZE_MIN: tiny frames are not worth a header
    out_.erase(frame_start_, 9);
  } else {
    out_[frame_start_] = static_cast<char>(kFrame);
    const std::string len = LE(n, 8);
    std::memcpy(out_.data() + frame_start_ + 1, len.data(), 8);
  }
  frame_start_ = std::string::npos;
}

void PickleWriter::Op(uint8_t opcode) { Emit(opcode); }

void PickleWriter::EmitGet(int64_t index) {
  if (index < 256) Emit(kBinGet, LE(index, 1));
  else Emit(kLongBinGet, LE(index, 4));
}

void PickleWriter::MemoizeAs(const void* id) {
  const int64_t index = next_memo_++;
  if (protocol_ >= 4) Emit(kMemoize);
  else if (index < 256) Emit(kBinPut, LE(index, 1));
  else Emit(kLongBinPut, LE(index, 4));
  if (id) memo_[id] = index;
}

void PickleWriter::Memoize() { MemoizeAs(nullptr); }

bool PickleWriter::GetMemo(const void* id) {
  if (!id) return false;
  const auto it = memo_.find(id);
  if (it == memo_.end()) return false;
  EmitGet(it->second);
  return true;
}

bool PickleWriter::GetNamed(const std::string& key) {
  const auto it = names_.find(key);
  if (it == names_.end()) return false;
  EmitGet(it->second);
  return true;
}

void PickleWriter::SaveStr(std::string_view s) {
  if (protocol_ >= 4 && s.size() < 256) EmitPayload(kShortBinUnicode, LE(s.size(), 1), s);
  else if (s.size() <= 0xffffffffu) EmitPayload(kBinUnicode, LE(s.size(), 4), s);
  else if (protocol_ >= 4) EmitPayload(kBinUnicode8, LE(s.size(), 8), s);
  else Throw("pickle protocol {} cannot hold a str of {} bytes (use protocol 4)", protocol_, s.size());
}

void PickleWriter::SaveNamedStr(std::string_view s) {
  const std::string key = std::string("\x01", 1) + std::string(s);
  if (GetNamed(key)) return;
  SaveStr(s);
  Memoize();
  names_[key] = next_memo_ - 1;
}

void PickleWriter::SaveBytes(std::string_view b) {
  if (protocol_ < 3) {
    // Python 3 at protocol 2 has no bytes opcode: it writes _codecs.encode(latin-1 text, 'latin1'), or
    // bytes() for the empty value.
    if (b.empty()) {
      SaveGlobal("builtins", "bytes");
      Emit(kEmptyTuple);
      Emit(kReduce);
      return;
    }
    SaveGlobal("_codecs", "encode");
    SaveStr(Latin1ToUtf8(b));
    Memoize();
    SaveNamedStr("latin1");
    Emit(kTuple2);
    Memoize();
    Emit(kReduce);
    return;
  }
  if (b.size() < 256) EmitPayload(kShortBinBytes, LE(b.size(), 1), b);
  else if (b.size() <= 0xffffffffu) EmitPayload(kBinBytes, LE(b.size(), 4), b);
  else if (protocol_ >= 4) EmitPayload(kBinBytes8, LE(b.size(), 8), b);
  else Throw("pickle protocol {} cannot hold bytes of {} bytes (use protocol 4)", protocol_, b.size());
}

void PickleWriter::SaveInt(int64_t v) {
  if (v >= 0 && v <= 0xff) return Emit(kBinInt1, LE(static_cast<uint64_t>(v), 1));
  if (v >= 0 && v <= 0xffff) return Emit(kBinInt2, LE(static_cast<uint64_t>(v), 2));
  if (v >= -0x80000000LL && v <= 0x7fffffffLL) return Emit(kBinInt, LE(static_cast<uint64_t>(v), 4));
  int n = 1;  // minimal two's complement length, as CPython's encode_long
  while (n < 8) {
    const int64_t lim = int64_t{1} << (8 * n - 1);
    if (v >= -lim && v < lim) break;
    ++n;
  }
  Emit(kLong1, LE(static_cast<uint64_t>(n), 1) + LE(static_cast<uint64_t>(v), n));
}

void PickleWriter::SaveFloat(double v) {
  const uint64_t bits = std::bit_cast<uint64_t>(v);
  std::string be(8, '\0');
  for (int k = 0; k < 8; ++k) be[k] = static_cast<char>((bits >> (8 * (7 - k))) & 0xff);
  Emit(kBinFloat, be);
}

void PickleWriter::SaveGlobal(std::string_view module, std::string_view name) {
  std::string mod(module);
  if (protocol_ < 3 && mod == "builtins") mod = "__builtin__";  // CPython's fix_imports
  const std::string key = std::string("\x02", 1) + mod + "\n" + std::string(name);
  if (GetNamed(key)) return;
  if (protocol_ >= 4) {
    SaveNamedStr(mod);
    SaveNamedStr(name);
    Emit(kStackGlobal);
  } else {
    Emit(kGlobal, mod + "\n" + std::string(name) + "\n");
  }
  Memoize();
  names_[key] = next_memo_ - 1;
}

void PickleWriter::SaveIntTuple(const std::vector<int64_t>& v) {
  if (v.empty()) return Emit(kEmptyTuple);
  if (v.size() > 3) Emit(kMark);
  for (int64_t x : v) SaveInt(x);
  Emit(v.size() == 1 ? kTuple1 : v.size() == 2 ? kTuple2 : v.size() == 3 ? kTuple3 : kTuple);
  Memoize();
}

void PickleWriter::SaveBatched(const std::vector<ValuePtr>& items, uint8_t many, uint8_t one) {
  for (size_t i = 0; i < items.size(); i += kBatch) {
    const size_t n = std::min(kBatch, items.size() - i);
    if (n == 1 && one != 0) {
      Save(items[i]);
      Emit(one);
      continue;
    }
    Emit(kMark);
    for (size_t k = 0; k < n; ++k) Save(items[i + k]);
    Emit(many);
  }
}

// dtype pickled as numpy does: numpy.dtype(name, False, True) + BUILD (3, byteorder, None, None, None,
// elsize, alignment, flags).
void PickleWriter::SaveDtype(const std::string& descr) {
  const std::string key = std::string("\x03", 1) + descr;
  if (GetNamed(key)) return;
  const DtypeInfo t = ParseDescr(descr, "pickle writer");
  std::string name, order = std::string(1, t.byteorder);
  int64_t elsize = -1, align = -1, flags = 0;
  switch (t.kind) {
    case 'O': name = "O8"; order = "|"; flags = 63; break;
    case 'U': name = "U" + std::to_string(t.itemsize / 4); elsize = t.itemsize; align = 4; flags = 8; break;
    case 'S': name = "S" + std::to_string(t.itemsize); order = "|"; elsize = t.itemsize; align = 1; break;
    case 'b': case 'i': case 'u': case 'f': case 'c':
      name = std::string(1, t.kind) + std::to_string(t.itemsize);
      if (t.itemsize == 1) order = "|";
      break;
    default: Throw("pickle writer: dtype '{}' is not supported", descr);
  }
  SaveGlobal("numpy", "dtype");
  SaveStr(name);
  Memoize();
  Emit(kNewFalse);
  Emit(kNewTrue);
  Emit(kTuple3);
  Memoize();
  Emit(kReduce);
  Memoize();
  names_[key] = next_memo_ - 1;
  Emit(kMark);
  SaveInt(3);
  SaveNamedStr(order);
  Emit(kNone);
  Emit(kNone);
  Emit(kNone);
  SaveInt(elsize);
  SaveInt(align);
  SaveInt(flags);
  Emit(kTuple);
  Memoize();
  Emit(kBuild);
}

// numpy's ndarray.__reduce__: _reconstruct(ndarray, (0,), b'b') + BUILD (1, shape, dtype, is_fortran, data).
void PickleWriter::SaveArray(const NdArray& a, const void* id) {
  a.CheckConsistent("pickle writer");
  SaveGlobal("numpy.core.multiarray", "_reconstruct");
  SaveGlobal("numpy", "ndarray");
  SaveIntTuple({0});
  if (!GetNamed(std::string("\x04", 1))) {
    SaveBytes("b");
    Memoize();
    names_[std::string("\x04", 1)] = next_memo_ - 1;
  }
  Emit(kTuple3);
  Memoize();
  Emit(kReduce);
  MemoizeAs(id);
  Emit(kMark);
  SaveInt(1);
  SaveIntTuple(a.shape);
  SaveDtype(a.is_object() ? "|O" : a.dtype);
  Emit(a.fortran_order ? kNewTrue : kNewFalse);
  if (a.is_object()) {
    Emit(kEmptyList);
    Memoize();
    SaveBatched(a.objects, kAppends, kAppend);
  } else {
    SaveBytes(a.data);
    Memoize();
  }
  Emit(kTuple);
  Memoize();
  Emit(kBuild);
}

void PickleWriter::Save(const Value& v) { SaveImpl(v, nullptr); }

void PickleWriter::Save(const ValuePtr& v) {
  if (!v) return Emit(kNone);
  if (GetMemo(v.get())) return;
  keep_alive_.push_back(v);
  SaveImpl(*v, v.get());
}

void PickleWriter::SaveImpl(const Value& v, const void* id) {
  if (++depth_ > kMaxDepth) Throw("pickle writer: values nested deeper than {} levels", kMaxDepth);
  switch (v.kind) {
    case Kind::kNone: Emit(kNone); break;
    case Kind::kBool: Emit(v.b ? kNewTrue : kNewFalse); break;
    case Kind::kInt: SaveInt(v.i); break;
    case Kind::kFloat: SaveFloat(v.f); break;
    case Kind::kStr:
      SaveStr(v.s);
      MemoizeAs(id);
      break;
    case Kind::kBytes:
      SaveBytes(v.s);
      MemoizeAs(id);
      break;
    case Kind::kTuple:
      if (v.items.empty()) {
        Emit(kEmptyTuple);
        break;
      }
      if (v.items.size() > 3) Emit(kMark);
      for (const ValuePtr& x : v.items) Save(x);
      Emit(v.items.size() == 1 ? kTuple1 : v.items.size() == 2 ? kTuple2 : v.items.size() == 3 ? kTuple3 : kTuple);
      MemoizeAs(id);
      break;
    case Kind::kList:
      Emit(kEmptyList);
      MemoizeAs(id);
      SaveBatched(v.items, kAppends, kAppend);
      break;
    case Kind::kDict: {
      Emit(kEmptyDict);
      MemoizeAs(id);
      std::vector<ValuePtr> flat;
      for (size_t i = 0; i < v.dict.size(); i += kBatch) {
        const size_t n = std::min(kBatch, v.dict.size() - i);
        if (n > 1) Emit(kMark);
        for (size_t k = 0; k < n; ++k) {
          Save(v.dict[i + k].first);
          Save(v.dict[i + k].second);
        }
        Emit(n > 1 ? kSetItems : kSetItem);
      }
      break;
    }
    case Kind::kSet:
      if (protocol_ >= 4) {
        Emit(kEmptySet);
        MemoizeAs(id);
        SaveBatched(v.items, kAddItems, 0);
      } else {  // set([items]) as CPython writes it before protocol 4
        SaveGlobal("builtins", "set");
        Emit(kEmptyList);
        Memoize();
        SaveBatched(v.items, kAppends, kAppend);
        Emit(kTuple1);
        Memoize();
        Emit(kReduce);
        MemoizeAs(id);
      }
      break;
    case Kind::kNdArray: SaveArray(v.array, id); break;
    case Kind::kGlobal: {
      std::string module = v.object.module, name = v.object.name;
      if (module.empty()) {
        const size_t dot = v.s.rfind('.');
        if (dot == std::string::npos) Throw("pickle writer: global '{}' has no module", v.s);
        module = v.s.substr(0, dot);
        name = v.s.substr(dot + 1);
      }
      SaveGlobal(module, name);
      break;
    }
    case Kind::kObject: {
      const Object& o = v.object;
      if (o.module == "torch") Throw("pickle writer: torch objects ({}.{}) are written by SaveTorchTensor", o.module, o.name);
      SaveGlobal(o.module, o.name);
      if (o.args) Save(o.args);
      else Emit(kEmptyTuple);
      if (IsDtypeObject(v)) {  // numpy.dtype(...) is a call, not a class instantiation
        Emit(kReduce);
      } else {
        if (o.args && o.args->kind != Kind::kTuple) Throw("pickle writer: arguments of {}.{} are not a tuple", o.module, o.name);
        Emit(kNewObj);
      }
      MemoizeAs(id);
      if (o.state) {
        Save(o.state);
        Emit(kBuild);
      }
      break;
    }
  }
  --depth_;
}

std::string PickleWriter::Finish() {
  Emit(kStop);
  CloseFrame();
  keep_alive_.clear();
  memo_.clear();
  names_.clear();
  return std::exchange(out_, std::string());
}

std::string Pickle(const Value& v, int protocol) {
  PickleWriter w(protocol);
  w.Save(v);
  return w.Finish();
}

void SavePickle(const fs::path& path, const Value& v, int protocol) { WriteFileAtomic(path, Pickle(v, protocol)); }

}  // namespace vpr::py
