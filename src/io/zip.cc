#include "io/zip.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include "util/error.h"

namespace vpr::zip {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50, kZip64LocatorSig = 0x07064b50, kDescriptorSig = 0x08074b50;
constexpr size_t kLocalHeaderSize = 30, kCentralHeaderSize = 46, kEndSize = 22;
constexpr size_t kTorchAlignment = 64;  // PyTorchStreamWriter's kFieldAlignment

uint16_t Get16(std::string_view b, size_t at) {
  return static_cast<uint16_t>(static_cast<uint8_t>(b[at]) | (static_cast<uint8_t>(b[at + 1]) << 8));
}
uint32_t Get32(std::string_view b, size_t at) {
  return static_cast<uint32_t>(Get16(b, at)) | (static_cast<uint32_t>(Get16(b, at + 2)) << 16);
}

void Put16(std::string& out, uint32_t v) {
  out.push_back(static_cast<char>(v & 0xff));
  out.push_back(static_cast<char>((v >> 8) & 0xff));
}
void Put32(std::string& out, uint32_t v) {
  Put16(out, v & 0xffff);
  Put16(out, v >> 16);
}
void Put64(std::string& out, uint64_t v) {
  Put32(out, static_cast<uint32_t>(v & 0xffffffffu));
  Put32(out, static_cast<uint32_t>(v >> 32));
}

std::string Inflate(std::string_view in, uint64_t size, const std::string& what) {
  // A deflate stream expands at most ~1032:1; a larger declared size is a corrupt header, not a reason to
  // allocate gigabytes.
  if (size > static_cast<uint64_t>(in.size()) * 1032 + 1024)
    ThrowInput("{}: declared size {} is impossible for {} compressed bytes", what, size, in.size());
  std::string out(size, '\0');
  z_stream zs{};
  if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) ThrowInput("{}: cannot initialise zlib", what);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = inflate(&zs, Z_FINISH);
  const uint64_t produced = zs.total_out;
  const char* msg = zs.msg;
  inflateEnd(&zs);
  if (rc != Z_STREAM_END)
    ThrowInput("{}: corrupt deflate data (zlib: {}, {} of {} bytes produced)", what, msg ? msg : std::to_string(rc),
               produced, size);
  if (produced != size) ThrowInput("{}: inflated to {} bytes, header says {}", what, produced, size);
  return out;
}

std::string Deflate(std::string_view in, const std::string& name) {
  z_stream zs{};
  if (deflateInit2(&zs, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    Throw("zip member '{}': cannot initialise zlib", name);
  std::string out(deflateBound(&zs, static_cast<uLong>(in.size())), '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) Throw("zip member '{}': deflate failed ({})", name, rc);
  return out;
}

}  // namespace

uint32_t Crc32(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large buffers in pieces.
  size_t done = 0;
  while (done < bytes.size()) {
    const size_t n = std::min<size_t>(bytes.size() - done, 1u << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), static_cast<uInt>(n));
    done += n;
  }
  return static_cast<uint32_t>(crc);
}

bool LooksLikeZip(std::string_view bytes) {
  return bytes.size() >= 4 && (Get32(bytes, 0) == kLocalSig || Get32(bytes, 0) == kEndSig);
}

Reader Reader::Open(const fs::path& path) { return Reader(ReadFile(path), path.string()); }

Reader::Reader(std::string bytes, std::string source) : bytes_(std::move(bytes)), source_(std::move(source)) {
  const std::string_view b = bytes_;
  if (b.size() < kEndSize) ThrowInput("{}: not a zip archive ({} bytes, no end-of-central-directory record)", source_, b.size());
  // The end record is the last 22 bytes plus an optional comment of up to 65535 bytes.
  size_t end = std::string::npos;
  const size_t lowest = b.size() >= kEndSize + 65535 ? b.size() - kEndSize - 65535 : 0;
  for (size_t at = b.size() - kEndSize + 1; at-- > lowest;) {
    if (Get32(b, at) == kEndSig && at + kEndSize + Get16(b, at + 20) == b.size()) {
      end = at;
      break;
    }
  }
  if (end == std::string::npos) ThrowInput("{}: not a zip archive (no end-of-central-directory record)", source_);
  const uint16_t disk = Get16(b, end + 4), cd_disk = Get16(b, end + 6);
  const uint16_t n_disk = Get16(b, end + 8), n_total = Get16(b, end + 10);
  const uint32_t cd_size = Get32(b, end + 12), cd_offset = Get32(b, end + 16);
  if (n_disk == 0xffff || n_total == 0xffff || cd_size == 0xffffffffu || cd_offset == 0xffffffffu)
    ThrowInput("{}: ZIP64 archive (more than 65535 members or over 4 GiB) is not supported", source_);
  if (disk != 0 || cd_disk != 0 || n_disk != n_total)
    ThrowInput("{}: multi-disk zip archives are not supported", source_);
  if (static_cast<uint64_t>(cd_offset) + cd_size > end)
    ThrowInput("{}: central directory (offset {}, {} bytes) runs past the end record at byte {}", source_, cd_offset,
               cd_size, end);
  size_t at = cd_offset;
  for (uint32_t i = 0; i < n_total; ++i) {
    if (at + kCentralHeaderSize > end || Get32(b, at) != kCentralSig)
      ThrowInput("{}: central directory entry {} at byte {} is malformed", source_, i, at);
    Entry e;
    e.flags = Get16(b, at + 8);
    e.method = Get16(b, at + 10);
    e.crc32 = Get32(b, at + 16);
    e.compressed_size = Get32(b, at + 20);
    e.size = Get32(b, at + 24);
    const size_t name_len = Get16(b, at + 28), extra_len = Get16(b, at + 30), comment_len = Get16(b, at + 32);
    e.local_header_offset = Get32(b, at + 42);
    if (at + kCentralHeaderSize + name_len + extra_len + comment_len > end)
      ThrowInput("{}: central directory entry {} at byte {} runs past the directory", source_, i, at);
    e.name.assign(b.substr(at + kCentralHeaderSize, name_len));
    if (e.compressed_size == 0xffffffffu || e.size == 0xffffffffu || e.local_header_offset == 0xffffffffu)
      ThrowInput("{}: member '{}' uses ZIP64 sizes (over 4 GiB), which are not supported", source_, e.name);
    entries_.push_back(std::move(e));
    at += kCentralHeaderSize + name_len + extra_len + comment_len;
  }
}

const Entry* Reader::Find(std::string_view name) const {
  for (const Entry& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

std::string Reader::Read(std::string_view name) const {
  const Entry* e = Find(name);
  if (!e) {
    std::vector<std::string> names;
    for (const Entry& x : entries_) names.push_back(x.name);
    ThrowInput("{}: no member '{}' (members: {})", source_, name, fmt::join(names, ", "));
  }
  return Read(*e);
}

std::string Reader::Read(const Entry& e) const {
  const std::string what = fmt::format("{}: member '{}'", source_, e.name);
  const std::string_view b = bytes_;
  if (e.flags & 0x1) ThrowInput("{} is encrypted, which is not supported", what);
  const uint64_t h = e.local_header_offset;
  if (h + kLocalHeaderSize > b.size() || Get32(b, h) != kLocalSig)
    ThrowInput("{}: no local file header at byte {}", what, h);
  // The local header's extra field may differ from the central one (torch pads it to align the data).
  const uint64_t data_at = h + kLocalHeaderSize + Get16(b, h + 26) + Get16(b, h + 28);
  if (data_at + e.compressed_size > b.size())
    ThrowInput("{}: data (byte {}, {} bytes) runs past the end of the archive ({} bytes)", what, data_at,
               e.compressed_size, b.size());
  const std::string_view raw = b.substr(data_at, e.compressed_size);
  std::string out;
  if (e.method == 0) {
    if (e.compressed_size != e.size)
      ThrowInput("{}: stored member with compressed size {} != size {}", what, e.compressed_size, e.size);
    out.assign(raw);
  } else if (e.method == 8) {
    out = Inflate(raw, e.size, what);
  } else {
    ThrowInput("{}: compression method {} is not supported (only stored = 0 and deflate = 8)", what, e.method);
  }
  const uint32_t crc = Crc32(out);
  if (crc != e.crc32) ThrowInput("{}: CRC-32 mismatch (expected {:08x}, got {:08x})", what, e.crc32, crc);
  return out;
}

void Writer::Add(const std::string& name, std::string_view data, bool deflate) {
  if (name.empty() || name.size() > 0xffff) Throw("zip member name '{}' has invalid length {}", name, name.size());
  if (style_ == Style::kTorch && deflate) Throw("zip member '{}': torch-style archives are stored, not deflated", name);
  const uint64_t limit = 0xfffffffeu;
  if (data.size() > limit || out_.size() > limit || entries_.size() >= 0xffff)
    Throw("zip member '{}': archive would need ZIP64 (over 4 GiB or 65535 members), which is not supported", name);
  Entry e;
  e.name = name;
  e.crc32 = Crc32(data);
  e.size = data.size();
  e.local_header_offset = out_.size();
  std::string compressed;
  if (deflate) {
    compressed = Deflate(data, name);
    e.method = 8;
    e.compressed_size = compressed.size();
  } else {
    e.compressed_size = data.size();
  }
  const std::string_view payload = deflate ? std::string_view(compressed) : data;
  if (style_ == Style::kTorch) {
    e.flags = 0x0808;  // data descriptor follows, UTF-8 names
    const size_t start = out_.size() + kLocalHeaderSize + name.size() + 4;
    const size_t pad = (kTorchAlignment - start % kTorchAlignment) % kTorchAlignment;
    Put32(out_, kLocalSig);
    Put16(out_, 0);  // version needed
    Put16(out_, e.flags);
    Put16(out_, 0);  // method
    Put16(out_, 0);  // time
    Put16(out_, 0);  // date
    Put32(out_, 0);  // crc, sizes: in the data descriptor
    Put32(out_, 0);
    Put32(out_, 0);
    Put16(out_, static_cast<uint32_t>(name.size()));
    Put16(out_, static_cast<uint32_t>(4 + pad));
    out_ += name;
    out_ += "FB";
    Put16(out_, static_cast<uint32_t>(pad));
    out_.append(pad, 'Z');
    out_.append(payload);
    Put32(out_, kDescriptorSig);
    Put32(out_, e.crc32);
    Put32(out_, static_cast<uint32_t>(e.compressed_size));
    Put32(out_, static_cast<uint32_t>(e.size));
  } else {
    const bool ascii = std::all_of(name.begin(), name.end(), [](char c) { return static_cast<uint8_t>(c) < 0x80; });
    e.flags = ascii ? 0 : 0x0800;
    Put32(out_, kLocalSig);
    Put16(out_, deflate ? 20 : 10);
    Put16(out_, e.flags);
    Put16(out_, e.method);
    Put16(out_, 0);     // 00:00:00
    Put16(out_, 0x21);  // 1980-01-01: fixed, so archives are reproducible
    Put32(out_, e.crc32);
    Put32(out_, static_cast<uint32_t>(e.compressed_size));
    Put32(out_, static_cast<uint32_t>(e.size));
    Put16(out_, static_cast<uint32_t>(name.size()));
    Put16(out_, 0);
    out_ += name;
    out_.append(payload);
  }
  entries_.push_back(std::move(e));
}

std::string Writer::Finish() {
  const uint64_t cd_offset = out_.size();
  for (const Entry& e : entries_) {
    const bool torch = style_ == Style::kTorch;
    Put32(out_, kCentralSig);
    Put16(out_, torch ? 0 : 20);                       // version made by
    Put16(out_, torch ? 0 : (e.method == 8 ? 20 : 10));  // version needed
    Put16(out_, e.flags);
    Put16(out_, e.method);
    Put16(out_, 0);
    Put16(out_, torch ? 0 : 0x21);
    Put32(out_, e.crc32);
    Put32(out_, static_cast<uint32_t>(e.compressed_size));
    Put32(out_, static_cast<uint32_t>(e.size));
    Put16(out_, static_cast<uint32_t>(e.name.size()));
    Put16(out_, 0);  // extra
    Put16(out_, 0);  // comment
    Put16(out_, 0);  // disk
    Put16(out_, 0);  // internal attributes
    Put32(out_, 0);  // external attributes
    Put32(out_, static_cast<uint32_t>(e.local_header_offset));
    out_ += e.name;
  }
  const uint64_t cd_size = out_.size() - cd_offset;
  if (out_.size() > 0xfffffffeu) Throw("zip archive would need ZIP64 (over 4 GiB), which is not supported");
  if (style_ == Style::kTorch) {
    // miniz (inside torch) always writes the ZIP64 end record and locator.
    const uint64_t zip64_end = out_.size();
    Put32(out_, kZip64EndSig);
    Put64(out_, 44);      // size of the remaining record
    Put16(out_, 0x031e);  // made by: Unix, 3.0
    Put16(out_, 0x002d);  // needed: 4.5
    Put32(out_, 0);
    Put32(out_, 0);
    Put64(out_, entries_.size());
    Put64(out_, entries_.size());
    Put64(out_, cd_size);
    Put64(out_, cd_offset);
    Put32(out_, kZip64LocatorSig);
    Put32(out_, 0);
    Put64(out_, zip64_end);
    Put32(out_, 1);
  }
  Put32(out_, kEndSig);
  Put16(out_, 0);
  Put16(out_, 0);
  Put16(out_, static_cast<uint32_t>(entries_.size()));
  Put16(out_, static_cast<uint32_t>(entries_.size()));
  Put32(out_, static_cast<uint32_t>(cd_size));
  Put32(out_, static_cast<uint32_t>(cd_offset));
  Put16(out_, 0);
  entries_.clear();
  return std::exchange(out_, std::string());
}

}  // namespace vpr::zip
