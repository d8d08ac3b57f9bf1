// Values of the pickle module: the Value tree, its typed access and factories, Python's hashing of dict keys,
// and the text conversions (UTF-8, latin-1) that str and bytes values need.
#include <algorithm>
#include <cmath>
#include <optional>

#include "io/pickle.h"
#include "io/pickle_detail.h"
#include "util/error.h"

namespace vpr::py {
namespace detail {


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

std::string Printable(std::string_view s, size_t max) {
  std::string out;
  for (char c : s.substr(0, max)) {
    const uint8_t u = static_cast<uint8_t>(c);
    if (u >= 0x20 && u < 0x7f && c != '\\') out.push_back(c);
    else out += fmt::format("\\x{:02x}", u);
  }
  if (s.size() > max) out += "...";
  return out;
}

std::optional<std::string> HashKey(const Value& v, int depth) {
  if (depth > 64) return std::nullopt;
  switch (v.kind) {
    case Kind::kNone: return std::string("N");
    case Kind::kBool: return std::string(v.b ? "i1" : "i0");
    case Kind::kInt: return fmt::format("i{}", v.i);
    case Kind::kFloat:
      if (std::isnan(v.f)) return std::nullopt;
      if (std::floor(v.f) == v.f && std::fabs(v.f) < 9.2e18) return fmt::format("i{}", static_cast<int64_t>(v.f));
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

}  // namespace detail

using namespace detail;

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

}  // namespace vpr::py
