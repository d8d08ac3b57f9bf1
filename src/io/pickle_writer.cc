// Pickle writer: numpy-compatible output (arrays as numpy pickles them), memoized like CPython's pickler,
// protocols 2-4 (torch.save uses 2).
#include <algorithm>
#include <bit>
#include <cstring>

#include "io/pickle.h"
#include "io/pickle_detail.h"
#include "util/error.h"

namespace vpr::py {

using namespace detail;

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
  const std::string key = fmt::format("\x01{}", s);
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
  std::string name;
  char order = t.byteorder;
  int64_t elsize = -1, align = -1, flags = 0;
  switch (t.kind) {
    case 'O': name = "O8"; order = '|'; flags = 63; break;
    case 'U': name = fmt::format("U{}", t.itemsize / 4); elsize = t.itemsize; align = 4; flags = 8; break;
    case 'S': name = fmt::format("S{}", t.itemsize); order = '|'; elsize = t.itemsize; align = 1; break;
    case 'b': case 'i': case 'u': case 'f': case 'c':
      name = fmt::format("{}{}", t.kind, t.itemsize);
      if (t.itemsize == 1) order = '|';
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
  SaveNamedStr(std::string_view(&order, 1));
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
