// A restricted reader (and a writer) for Python pickles: it builds plain values only and never executes
// anything from a file. Allowed: None, bool, int, float, str, bytes, list, tuple, dict, set; numpy arrays,
// dtypes and scalars (numpy.core.multiarray._reconstruct / scalar, numpy.dtype, _frombuffer); torch tensor
// rebuild functions and storages (see torch_pt.h); sklearn estimators and OrderedDict as plain state. Any
// other global is refused with an error naming it, the file and the byte offset.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "util/fs.h"

namespace vpr::py {

struct Value;
using ValuePtr = std::shared_ptr<Value>;

// A numpy descr split into its parts: "<f4" -> {'<', 'f', 4}; "<U27" -> {'<', 'U', 108} (itemsize in bytes);
// "|O" -> {'|', 'O', 8}. Throws InputError naming `what` for descrs that are not a simple (non-structured) type.
struct DtypeInfo {
  char byteorder = '<';  // '<', '>' or '|' ('=' is normalised to '<')
  char kind = 'f';       // numpy kind letter: b i u f c U S O V M m
  int64_t itemsize = 0;
};
DtypeInfo ParseDescr(std::string_view descr, std::string_view what);

// IEEE half precision bits -> float (numpy float16, torch HalfStorage).
float HalfToFloat(uint16_t bits);

enum class Kind { kNone, kBool, kInt, kFloat, kStr, kBytes, kList, kTuple, kDict, kSet, kNdArray, kObject, kGlobal };

// A numpy array. `dtype` is numpy's descr string ("<f4", "<f8", "<i8", "|b1", "|u1", "<U27", "|O", ...).
// Non-object arrays keep their raw bytes in C or Fortran order as pickled; object arrays (dtype "|O") keep
// their elements in `objects` (C order).
struct NdArray {
  std::string dtype;
  std::vector<int64_t> shape;
  bool fortran_order = false;
  std::string data;
  std::vector<ValuePtr> objects;

  int64_t size() const;                // product of shape
  bool is_object() const { return dtype == "|O" || dtype == "O"; }
  // Element conversion in C order, with a clear error for unsupported dtypes.
  std::vector<double> ToDoubles(std::string_view what) const;
  std::vector<float> ToFloats(std::string_view what) const;
  std::vector<int64_t> ToInt64s(std::string_view what) const;
  std::vector<std::string> ToStrings(std::string_view what) const;  // "<Uk", "|Sk" and object arrays of str
  // Throws InputError naming `what` unless the raw data size matches shape and dtype (object arrays: the
  // number of objects).
  void CheckConsistent(std::string_view what) const;

  // C-order arrays built from values ("<f4", "<f8", "<i8"; strings as "<U{longest}").
  static NdArray FromFloats(std::vector<int64_t> shape, const std::vector<float>& v);
  static NdArray FromDoubles(std::vector<int64_t> shape, const std::vector<double>& v);
  static NdArray FromInt64s(std::vector<int64_t> shape, const std::vector<int64_t>& v);
  static NdArray FromStrings(std::vector<int64_t> shape, const std::vector<std::string>& v);  // UTF-8 in
  static NdArray FromObjects(std::vector<int64_t> shape, std::vector<ValuePtr> v);           // dtype "|O"
};

// An object of an allowed class, kept as data: its class name, constructor args and BUILD state.
struct Object {
  std::string module, name;
  ValuePtr args;   // tuple or null
  ValuePtr state;  // usually a dict, or null
};

struct Value {
  Kind kind = Kind::kNone;
  bool b = false;
  int64_t i = 0;            // kInt (ints beyond 64 bits are refused)
  double f = 0.0;           // kFloat
  std::string s;            // kStr (UTF-8), kBytes, kGlobal ("module.name")
  std::vector<ValuePtr> items;                        // kList, kTuple, kSet (frozensets too)
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;    // kDict (insertion order)
  NdArray array;            // kNdArray (numpy scalars are 0-d arrays)
  Object object;            // kObject; for kGlobal also object.module / object.name

  // Typed access; errors name `what` (e.g. "gnd_roxford5k.pkl: gnd[3].easy") and the actual kind.
  bool IsNone() const { return kind == Kind::kNone; }
  int64_t AsInt(std::string_view what) const;        // int, bool, or integer 0-d array
  double AsDouble(std::string_view what) const;      // float, int, or numeric 0-d array
  const std::string& AsStr(std::string_view what) const;
  const std::vector<ValuePtr>& AsSeq(std::string_view what) const;  // list or tuple
  const NdArray& AsArray(std::string_view what) const;
  // Dict lookup by string key (also works on an Object's state dict); nullptr when absent.
  ValuePtr Find(std::string_view key) const;
  ValuePtr Get(std::string_view key, std::string_view what) const;  // throws when absent

  static ValuePtr None();
  static ValuePtr Bool(bool v);
  static ValuePtr Int(int64_t v);
  static ValuePtr Float(double v);
  static ValuePtr Str(std::string v);
  static ValuePtr Bytes(std::string v);
  static ValuePtr List(std::vector<ValuePtr> v);
  static ValuePtr Tuple(std::vector<ValuePtr> v);
  static ValuePtr Dict(std::vector<std::pair<ValuePtr, ValuePtr>> v);
  static ValuePtr Array(NdArray a);
  static ValuePtr Set(std::vector<ValuePtr> v);
  static ValuePtr Global(std::string module, std::string name);
  static ValuePtr MakeObject(Object o);

  Value() = default;
  Value(const Value&) = default;
  Value(Value&&) = default;
  Value& operator=(const Value&) = default;
  Value& operator=(Value&&) = default;
  // Releases nested values iteratively, so a hostile, deeply nested pickle cannot overflow the stack.
  ~Value();
};

std::string KindName(Kind k);

struct UnpickleOptions {
  std::string source;  // file name used in error messages
  // Called for persistent ids (torch storages); absent -> persistent ids are an error.
  std::function<ValuePtr(const ValuePtr& pid)> persistent_load;
  // Further classes ("module.name") accepted as data objects (NEWOBJ / copyreg._reconstructor + BUILD give a
  // kObject with the state), beside the built-in sklearn PCA paths. Never executed.
  std::vector<std::string> extra_classes;
};

ValuePtr Unpickle(std::string_view bytes, const UnpickleOptions& options);
ValuePtr LoadPickle(const fs::path& path);  // whole file, no persistent ids

// Writer: protocol 2 by default (what torch.save uses), or 3/4. NdArray values are written the way numpy
// pickles them (numpy.core.multiarray._reconstruct + numpy.dtype); Objects as NEWOBJ + BUILD.
std::string Pickle(const Value& v, int protocol = 2);
void SavePickle(const fs::path& path, const Value& v, int protocol = 4);

// The opcode-level writer behind Pickle(), for callers that need constructs a Value cannot express
// (torch.save's persistent ids). It memoizes like CPython's pickler: every string, bytes, tuple, list, dict,
// global and reduce result gets a BINPUT/MEMOIZE, repeated globals and the same ValuePtr give BINGET.
class PickleWriter {
 public:
  explicit PickleWriter(int protocol);  // 2, 3 or 4; writes PROTO
  void Save(const Value& v);            // any value; ValuePtr children are memoized by identity
  void Save(const ValuePtr& v);         // memoized by identity (kept alive until Finish)
  void SaveGlobal(std::string_view module, std::string_view name);  // GLOBAL / STACK_GLOBAL, memoized
  void Op(uint8_t opcode);              // a bare opcode (MARK, TUPLE, REDUCE, BUILD, BINPERSID, ...)
  void Memoize();                       // BINPUT / LONG_BINPUT / MEMOIZE of the top of the stack
  std::string Finish();                 // STOP, frames closed; the writer must not be used afterwards

 private:
  void Emit(uint8_t opcode, std::string_view arg = {});
  void EmitPayload(uint8_t opcode, std::string_view length, std::string_view payload);
  void CloseFrame();
  void EmitGet(int64_t index);
  void MemoizeAs(const void* id);
  bool GetMemo(const void* id);       // emits a GET and returns true when `id` is memoized
  bool GetNamed(const std::string& key);
  void SaveImpl(const Value& v, const void* id);
  void SaveStr(std::string_view s);
  void SaveNamedStr(std::string_view s);  // memoized by content (global names, '<', 'latin1')
  void SaveBytes(std::string_view b);
  void SaveInt(int64_t v);
  void SaveFloat(double v);
  void SaveIntTuple(const std::vector<int64_t>& v);
  void SaveArray(const NdArray& a, const void* id);
  void SaveDtype(const std::string& descr);
  void SaveBatched(const std::vector<ValuePtr>& items, uint8_t many, uint8_t one);

  int protocol_;
  std::string out_;
  size_t frame_start_ = std::string::npos;  // protocol 4: offset of the open frame's FRAME opcode
  int64_t next_memo_ = 0;
  int depth_ = 0;
  std::map<const void*, int64_t> memo_;               // ValuePtr identity -> memo index
  std::map<std::string, int64_t, std::less<>> names_;  // globals, global names, dtypes -> memo index
  std::vector<ValuePtr> keep_alive_;
};

}  // namespace vpr::py
