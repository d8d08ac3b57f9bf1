// Restricted unpickler (SPEC section 3, last paragraph: pickles are read as plain data; no global outside a
// fixed list is ever resolved and nothing is executed). The allowed callables are emulated here: numpy array /
// dtype / scalar reconstruction, _codecs.encode (Python 3 bytes at protocol 2), OrderedDict,
// set/frozenset/bytes/bytearray, copyreg._reconstructor and torch's tensor rebuild functions.
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "io/pickle.h"
#include "io/pickle_detail.h"
#include "util/error.h"

namespace vpr::py {
namespace {

using namespace detail;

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

  // Limits far above what torch.save, sklearn and numpy pickles need, so a hostile file gets a named error
  // instead of exhausting memory one opcode at a time.
  static constexpr size_t kMaxStack = size_t{1} << 24, kMaxMarks = size_t{1} << 16, kMaxMemo = size_t{1} << 24;

  void Push(ValuePtr v, bool track = true) {
    if (stack_.size() >= kMaxStack) Fail("more than {} values on the stack", kMaxStack);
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

  void MemoPut(uint64_t key) {
    if (memo_.size() >= kMaxMemo && !memo_.count(key)) Fail("more than {} memo entries", kMaxMemo);
    memo_[key] = Top();
  }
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
        if (metastack_.size() >= kMaxMarks) Fail("MARKs nested more than {} deep", kMaxMarks);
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

}  // namespace vpr::py
