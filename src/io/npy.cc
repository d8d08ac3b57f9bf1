// .npy format (numpy.lib.format): magic "\x93NUMPY", version, header length (2 bytes in 1.0, 4 bytes in 2.0
// and 3.0), a Python dict literal {'descr', 'fortran_order', 'shape'} padded to 64 bytes, then the raw data, or
// for object arrays a pickle (protocol 3) of the whole array.
#include "io/npy.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>

#include "util/error.h"

namespace vpr {
namespace {

constexpr std::string_view kMagic = "\x93NUMPY";
constexpr size_t kAlign = 64;          // numpy's ARRAY_ALIGN
constexpr size_t kGrowthDigits = 21;   // numpy's GROWTH_AXIS_MAX_DIGITS (room to grow the header in place)

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<int64_t> shape;
};

// Parses the header dict literal; errors name the file and the character offset inside the header.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& file) : s_(text), file_(file) {}

  Header Parse() {
    Header h;
    bool seen_descr = false, seen_order = false, seen_shape = false;
    Skip();
    Expect('{');
    while (true) {
      Skip();
      if (Peek() == '}') {
        ++i_;
        break;
      }
      const std::string key = String();
      Skip();
      Expect(':');
      Skip();
      if (key == "descr") {
        if (Peek() == '[') Fail("structured dtypes (descr is a list) are not supported");
        h.descr = String();
        seen_descr = true;
      } else if (key == "fortran_order") {
        h.fortran_order = Bool();
        seen_order = true;
      } else if (key == "shape") {
        h.shape = Tuple();
        seen_shape = true;
      } else {
        Fail(fmt::format("unexpected key '{}'", key));
      }
      Skip();
      if (Peek() == ',') ++i_;
    }
    if (!seen_descr || !seen_order || !seen_shape)
      Fail("header lacks one of 'descr', 'fortran_order', 'shape'");
    return h;
  }

 private:
  [[noreturn]] void Fail(const std::string& msg) const {
    ThrowInput("{}: .npy header, character {}: {} (header: {})", file_, i_, msg, std::string(s_.substr(0, 200)));
  }
  char Peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void Skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void Expect(char c) {
    if (Peek() != c) Fail(fmt::format("expected '{}'", c));
    ++i_;
  }
  std::string String() {
    const char q = Peek();
    if (q != '\'' && q != '"') Fail("expected a quoted string");
    const size_t end = s_.find(q, i_ + 1);
    if (end == std::string_view::npos) Fail("unterminated string");
    std::string r(s_.substr(i_ + 1, end - i_ - 1));
    i_ = end + 1;
    return r;
  }
  bool Bool() {
    if (s_.substr(i_, 4) == "True") {
      i_ += 4;
      return true;
    }
    if (s_.substr(i_, 5) == "False") {
      i_ += 5;
      return false;
    }
    Fail("expected True or False");
  }
  std::vector<int64_t> Tuple() {
    std::vector<int64_t> v;
    Expect('(');
    while (true) {
      Skip();
      if (Peek() == ')') {
        ++i_;
        return v;
      }
      int64_t x = 0;
      const auto [p, ec] = std::from_chars(s_.data() + i_, s_.data() + s_.size(), x);
      if (ec != std::errc() || x < 0) Fail("expected a non-negative dimension");
      i_ = p - s_.data();
      if (Peek() == 'L') ++i_;  // Python 2 long literal
      v.push_back(x);
      Skip();
      if (Peek() == ',') ++i_;
      else if (Peek() != ')') Fail("expected ',' or ')' in shape");
    }
  }

  std::string_view s_;
  const std::string& file_;
  size_t i_ = 0;
};

std::string NormalizeDescr(const std::string& descr) {
  const py::DtypeInfo t = py::ParseDescr(descr, "SaveNpy");
  if (t.kind == 'O') return "|O";
  const int64_t n = t.kind == 'U' ? t.itemsize / 4 : t.itemsize;
  return std::string(1, t.byteorder) + t.kind + std::to_string(n);
}

std::string ShapeRepr(const std::vector<int64_t>& shape) {
  if (shape.empty()) return "()";
  if (shape.size() == 1) return fmt::format("({},)", shape[0]);
  return fmt::format("({})", fmt::join(shape, ", "));
}

}  // namespace

py::NdArray LoadNpy(const fs::path& path) { return ParseNpy(ReadFile(path), path.string()); }

py::NdArray ParseNpy(std::string_view bytes, const std::string& file) {
  if (bytes.size() < 10 || bytes.substr(0, 6) != kMagic)
    ThrowInput("{}: not a .npy file (no \\x93NUMPY magic)", file);
  const int major = static_cast<uint8_t>(bytes[6]), minor = static_cast<uint8_t>(bytes[7]);
  size_t header_len = 0, at = 0;
  if (major == 1) {
    header_len = static_cast<uint8_t>(bytes[8]) | (static_cast<size_t>(static_cast<uint8_t>(bytes[9])) << 8);
    at = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) ThrowInput("{}: truncated .npy header", file);
    for (int k = 3; k >= 0; --k) header_len = (header_len << 8) | static_cast<uint8_t>(bytes[8 + k]);
    at = 12;
  } else {
    ThrowInput("{}: unsupported .npy format version {}.{} (1.0, 2.0 and 3.0 are supported)", file, major, minor);
  }
  if (header_len > bytes.size() - at)
    ThrowInput("{}: .npy header of {} bytes runs past the end of the file ({} bytes)", file, header_len, bytes.size());
  // Versions 1 and 2 use latin-1 header text, version 3 UTF-8; the keys and values we accept are ASCII.
  Header h = HeaderParser(bytes.substr(at, header_len), file).Parse();
  at += header_len;

  py::NdArray a;
  a.dtype = h.descr;
  a.shape = h.shape;
  a.fortran_order = h.fortran_order;
  const py::DtypeInfo t = py::ParseDescr(h.descr, file);
  if (t.kind == 'O') {
    // The payload is a pickle of the whole array; it goes through the restricted unpickler.
    py::UnpickleOptions opt;
    opt.source = file + " (object array pickle)";
    const py::ValuePtr v = py::Unpickle(bytes.substr(at), opt);
    if (v->kind != py::Kind::kNdArray || !v->array.is_object())
      ThrowInput("{}: object .npy payload is a {}, expected an object ndarray", file, py::KindName(v->kind));
    if (v->array.shape != h.shape)
      ThrowInput("{}: header shape {} but the pickled array has shape {}", file, h.shape, v->array.shape);
    a = v->array;
    a.dtype = "|O";
    return a;
  }
  int64_t n = 1;
  for (int64_t d : h.shape) {
    if (d != 0 && n > std::numeric_limits<int64_t>::max() / d / std::max<int64_t>(t.itemsize, 1))
      ThrowInput("{}: shape {} is too large", file, h.shape);
    n *= d;
  }
  const uint64_t want = static_cast<uint64_t>(n) * static_cast<uint64_t>(t.itemsize);
  const uint64_t have = bytes.size() - at;
  if (have != want)
    ThrowInput("{}: {} {} needs {} bytes of data after the header, the file has {}", file, h.descr, h.shape, want,
               have);
  a.data = bytes.substr(at);
  return a;
}

void SaveNpy(const fs::path& path, const py::NdArray& array) {
  array.CheckConsistent(path.string());
  const std::string descr = NormalizeDescr(array.dtype);
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': {}, 'shape': {}, }}", descr,
                                   array.fortran_order ? "True" : "False", ShapeRepr(array.shape));
  // Same layout as numpy 1.24: spare spaces to grow the leading (trailing for Fortran) axis in place, then
  // padding so that the data starts at a multiple of 64 bytes.
  if (!array.shape.empty()) {
    const std::string d = std::to_string(array.fortran_order ? array.shape.back() : array.shape.front());
    if (d.size() < kGrowthDigits) header.append(kGrowthDigits - d.size(), ' ');
  }
  int major = 1;
  size_t prefix = 10;
  size_t pad = kAlign - (prefix + header.size() + 1) % kAlign;
  if (header.size() + 1 + pad > 0xffff) {
    major = 2;
    prefix = 12;
    pad = kAlign - (prefix + header.size() + 1) % kAlign;
  }
  header.append(pad, ' ');
  header.push_back('\n');
  std::string out(kMagic);
  out.push_back(static_cast<char>(major));
  out.push_back(0);
  const uint64_t hl = header.size();
  for (size_t k = 0; k < prefix - 8; ++k) out.push_back(static_cast<char>((hl >> (8 * k)) & 0xff));
  out += header;
  if (descr == "|O") {
    py::Value v;
    v.kind = py::Kind::kNdArray;
    v.array = array;
    v.array.dtype = "|O";
    out += py::Pickle(v, 3);  // numpy.save pickles object arrays with protocol 3
  } else {
    out += array.data;
  }
  WriteFileAtomic(path, out);
}

}  // namespace vpr
