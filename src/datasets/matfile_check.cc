#include "datasets/matfile_check.h"

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <list>

#include "util/error.h"

namespace vpr::mat {
namespace {

// MAT v5 data types (the MAT-file format reference, table 1-1).
enum : uint32_t { kInt8 = 1, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kSingle, kDouble = 9, kInt64 = 12, kUInt64,
                  kMatrix, kCompressed, kUtf8, kUtf16, kUtf32 };
// MAT array classes.
enum : uint32_t { kCellClass = 1, kStructClass, kObjectClass, kCharClass, kSparseClass, kDoubleClass,
                  kUInt64Class = 15, kFunctionClass, kOpaqueClass };
constexpr int kMaxDepth = 64;
constexpr size_t kMaxInflated = size_t{1} << 30;

// Bytes per element of a data type; 0 for types that hold no plain numbers.
size_t TypeBytes(uint32_t type) {
  switch (type) {
    case kInt8: case kUInt8: case kUtf8: return 1;
    case kInt16: case kUInt16: case kUtf16: return 2;
    case kInt32: case kUInt32: case kSingle: case kUtf32: return 4;
    case kDouble: case kInt64: case kUInt64: return 8;
    default: return 0;
  }
}

struct Element {
  uint32_t type = 0;
  std::string_view data;
  size_t offset = 0;  // of the tag, in the file (or in the inflated stream, see Walker::where)
};

class Walker {
 public:
  Walker(const std::string& source, bool swap) : source_(source), swap_(swap) {}

  // The top-level elements of `v` (the file after its header, or an inflated stream).
  void Elements(std::string_view v, size_t base, int depth, bool inflated) {
    size_t pos = 0;
    while (pos < v.size()) {
      const Element e = Next(v, pos, base, inflated);
      if (e.type == kCompressed) {
        if (depth > 0) Fail(e.offset, "a compressed element inside a compressed element");
        in_compressed_ = true;
        Elements(Inflate(e), e.offset, depth + 1, true);
        in_compressed_ = false;
        where_.clear();
      } else if (e.type == kMatrix) {
        Matrix(e, depth + 1);
      }
    }
  }

 private:
  uint32_t U32(std::string_view v, size_t at) const {
    uint32_t x;
    std::memcpy(&x, v.data() + at, 4);
    return swap_ ? __builtin_bswap32(x) : x;
  }

  template <typename... Args>
  [[noreturn]] void Fail(size_t offset, fmt::format_string<Args...> f, Args&&... args) const {
    ThrowInput("{}: corrupt MAT file at byte {}{}: {}", source_, offset, where_,
               fmt::format(f, std::forward<Args>(args)...));
  }

  // The element at `pos` of `v` (small or normal format); advances `pos` past it and its padding (which may be
  // missing at the end).
  Element Next(std::string_view v, size_t& pos, size_t base, bool lenient) {
    Element e;
    e.offset = base + pos;
    if (v.size() - pos < 8) Fail(e.offset, "an element tag needs 8 bytes, {} remain", v.size() - pos);
    uint32_t type = U32(v, pos), n = 0;
    if (type >> 16) {  // small data element: 2 bytes length, 2 bytes type, 4 bytes data
      n = type >> 16;
      type &= 0xFFFF;
      if (n > 4) Fail(e.offset, "a small element declares {} bytes (at most 4)", n);
      e.type = type;
      e.data = v.substr(pos + 4, n);
      pos += 8;
      return e;
    }
    n = U32(v, pos + 4);
    const size_t avail = v.size() - pos - 8;
    size_t len = n;
    if (len > avail) {
      // matio's compressed writer counts padding it does not write, in every enclosing matrix. Inside inflated
      // data a matrix is checked against the bytes that are there, whatever it declares.
      if (!(lenient && type == kMatrix))
        Fail(e.offset, "element of type {} declares {} bytes, only {} remain", type, n, avail);
      len = avail;
    }
    e.type = type;
    e.data = v.substr(pos + 8, len);
    pos += 8 + std::min(avail, (len + 7) / 8 * 8);
    return e;
  }

  std::string_view Inflate(const Element& e) {
    inflated_.emplace_back();
    std::string& out = inflated_.back();
    z_stream z{};
    if (inflateInit(&z) != Z_OK) Fail(e.offset, "zlib cannot start");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(e.data.data()));
    z.avail_in = static_cast<uInt>(e.data.size());
    int r = Z_OK;
    while (r == Z_OK) {
      if (out.size() >= kMaxInflated) {
        inflateEnd(&z);
        Fail(e.offset, "a compressed element inflates to more than {} bytes", kMaxInflated);
      }
      const size_t old = out.size();
      out.resize(std::max<size_t>(4096, std::min(old * 2, kMaxInflated)));
      z.next_out = reinterpret_cast<Bytef*>(out.data() + old);
      z.avail_out = static_cast<uInt>(out.size() - old);
      r = inflate(&z, Z_NO_FLUSH);
      out.resize(out.size() - z.avail_out);
      if (r == Z_BUF_ERROR && z.avail_in == 0) break;  // input ended without the stream's end
    }
    inflateEnd(&z);
    if (r != Z_STREAM_END && r != Z_OK && r != Z_BUF_ERROR)
      Fail(e.offset, "a compressed element does not inflate (zlib error {})", r);
    where_ = fmt::format(" (inflated byte offsets of the element at {})", e.offset);
    return out;
  }

  Element Sub(const Element& m, size_t& pos, const char* what) {
    if (pos >= m.data.size()) Fail(m.offset, "the matrix ends before its {}", what);
    return Next(m.data, pos, m.offset + 8, in_compressed_);
  }

  // Checks a matrix; returns the bytes its sub-elements take (inside inflated data that, not what the matrix
  // declares, is where the next element starts).
  size_t Matrix(const Element& m, int depth) {
    if (depth > kMaxDepth) Fail(m.offset, "cells or structs nested more than {} deep", kMaxDepth);
    if (m.data.empty()) return 0;  // an empty matrix (e.g. an empty struct field)
    size_t pos = 0;
    const Element flags = Sub(m, pos, "array flags");
    if (flags.data.size() < 8) Fail(flags.offset, "array flags of {} bytes, expected 8", flags.data.size());
    const uint32_t cls = U32(flags.data, 0) & 0xFF;
    const bool complex = U32(flags.data, 0) & 0x800;
    const Element dims = Sub(m, pos, "dimensions");
    if (dims.type != kInt32 || dims.data.size() % 4 || dims.data.size() < 8)
      Fail(dims.offset, "dimensions must be at least two int32 values ({} bytes of type {})", dims.data.size(), dims.type);
    uint64_t numel = 1;
    for (size_t i = 0; i < dims.data.size(); i += 4) {
      const int32_t d = static_cast<int32_t>(U32(dims.data, i));
      if (d < 0) Fail(dims.offset, "dimension {} is negative ({})", i / 4 + 1, d);
      if (__builtin_mul_overflow(numel, static_cast<uint64_t>(d), &numel))
        Fail(dims.offset, "the dimensions' product overflows");
    }
    const Element name = Sub(m, pos, "name");
    (void)name;
    switch (cls) {
      case kCellClass: Children(m, pos, numel, 1, depth, "cell"); break;
      case kStructClass:
      case kObjectClass: {
        if (cls == kObjectClass) (void)Sub(m, pos, "class name");
        const Element len = Sub(m, pos, "field name length");
        const uint32_t flen = len.data.size() >= 4 ? U32(len.data, 0) : 0;
        const Element names = Sub(m, pos, "field names");
        if (flen == 0 && !names.data.empty()) Fail(len.offset, "field names of length 0");
        const uint64_t fields = flen ? names.data.size() / flen : 0;
        Children(m, pos, numel, fields, depth, "struct");
        break;
      }
      case kCharClass: Data(m, pos, numel, complex, true); break;
      case kSparseClass:  // ir, jc, pr: plain elements, already bounded by the matrix
      case kFunctionClass:
      case kOpaqueClass: return m.data.size();
      default:
        if (cls < kDoubleClass || cls > kUInt64Class) Fail(flags.offset, "unknown array class {}", cls);
        Data(m, pos, numel, complex, false);
    }
    return std::min(pos, m.data.size());
  }

  void Children(const Element& m, size_t& pos, uint64_t numel, uint64_t fields, int depth, const char* what) {
    uint64_t count = 0;
    const uint64_t rest = m.data.size() - std::min(pos, m.data.size());
    if (__builtin_mul_overflow(numel, fields, &count) || count > rest / 8)
      Fail(m.offset, "a {} of {} elements x {} fields needs 8 bytes or more per element, the matrix has {} bytes left",
           what, numel, fields, rest);
    for (uint64_t i = 0; i < count; ++i) {
      const size_t at = pos;
      Element c = Sub(m, pos, "elements");
      if (c.type != kMatrix) Fail(c.offset, "element {} of a {} has type {}, expected a matrix (14)", i + 1, what, c.type);
      if (!in_compressed_ || c.data.empty()) {
        Matrix(c, depth + 1);
        continue;
      }
      c.data = m.data.substr(at + 8);  // what it declares may include padding that was never written
      pos = std::min(m.data.size(), at + 8 + (Matrix(c, depth + 1) + 7) / 8 * 8);
    }
  }

  void Data(const Element& m, size_t& pos, uint64_t numel, bool complex, bool chars) {
    for (int part = 0; part < (complex ? 2 : 1); ++part) {
      if (numel == 0 && pos >= m.data.size()) return;
      const Element d = Sub(m, pos, part ? "imaginary part" : "data");
      const size_t width = TypeBytes(d.type);
      if (width == 0) Fail(d.offset, "{} data of type {}", chars ? "char" : "numeric", d.type);
      // UTF-8 chars take at least one byte each; every other type exactly its width.
      if (d.data.size() / width < numel)
        Fail(d.offset, "{} data of {} bytes (type {}) for {} elements", chars ? "char" : "numeric", d.data.size(),
             d.type, numel);
    }
  }

  const std::string& source_;
  bool swap_;
  bool in_compressed_ = false;
  std::string where_;
  std::list<std::string> inflated_;  // stable addresses: views into them are kept
};

}  // namespace

void CheckV5Structure(std::string_view bytes, const std::string& source) {
  if (bytes.size() < 128) ThrowInput("{}: a MAT v5 file has a 128-byte header, the file has {} bytes", source, bytes.size());
  const std::string_view endian = bytes.substr(126, 2);
  if (endian != "IM" && endian != "MI")
    ThrowInput("{}: corrupt MAT v5 header: endian indicator '{}', expected 'IM' or 'MI'", source, endian);
  Walker w(source, endian == "MI");
  w.Elements(bytes.substr(128), 128, 0, false);
}

}  // namespace vpr::mat
