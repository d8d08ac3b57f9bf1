// Internals shared by the four parts of the pickle module (pickle_unpickler.cc, pickle_ndarray.cc,
// pickle_value.cc, pickle_writer.cc); not part of the io library's interface.
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/pickle.h"

namespace vpr::py::detail {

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

// ---------------------------------------------------------------------------------------------------------
// Text helpers (pickle_value.cc)

void AppendUtf8(std::string& out, char32_t c);
// Decodes UTF-8 (surrogates allowed, as Python's 'surrogatepass'); false on malformed input.
bool DecodeUtf8(std::string_view s, std::vector<char32_t>& out);
std::string Latin1ToUtf8(std::string_view b);
// str -> bytes with the latin-1 codec; nullopt when a character is above U+00FF or the text is not UTF-8.
std::optional<std::string> Utf8ToLatin1(std::string_view s);
bool IsAscii(std::string_view s);
std::string Printable(std::string_view s, size_t max = 60);

// Python's hash/equality for dict keys and set items, as a canonical string; nullopt for values that are
// unhashable or compared by identity (no de-duplication then).
std::optional<std::string> HashKey(const Value& v, int depth = 0);
std::string Describe(const Value& v);

// ---------------------------------------------------------------------------------------------------------
// Element access and dtypes (pickle_ndarray.cc)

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

enum class Num { kFloat, kSigned, kUnsigned, kBool, kNone };
Num NumClass(const DtypeInfo& t);

bool IsDtypeObject(const Value& v);
// numpy.dtype(...) + BUILD state -> descr string ("<f4", "|b1", "<U5", "|O").
std::string DescrOfDtype(const Value& dt, std::string_view what);
int64_t CheckedProduct(const std::vector<int64_t>& shape, std::string_view what);

}  // namespace vpr::py::detail
