// A minimal zip archive reader and writer: enough for torch.save files (stored members, 64-byte aligned) and
// .npz-style archives (stored or deflated members). ZIP64 archives, encryption, multi-disk archives and
// compression methods other than stored/deflate are refused with an error naming the archive.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "util/fs.h"

namespace vpr::zip {

struct Entry {
  std::string name;
  uint16_t method = 0;  // 0 = stored, 8 = deflate
  uint16_t flags = 0;
  uint32_t crc32 = 0;
  uint64_t compressed_size = 0;
  uint64_t size = 0;  // uncompressed
  uint64_t local_header_offset = 0;
};

uint32_t Crc32(std::string_view bytes);

class Reader {
 public:
  static Reader Open(const fs::path& path);  // reads the whole file
  // `source` names the archive in error messages.
  Reader(std::string bytes, std::string source);

  const std::string& source() const { return source_; }
  const std::vector<Entry>& entries() const { return entries_; }
  const Entry* Find(std::string_view name) const;  // nullptr when absent
  // Member contents (inflated, CRC checked).
  std::string Read(const Entry& entry) const;
  std::string Read(std::string_view name) const;  // throws when absent

 private:
  std::string bytes_;
  std::string source_;
  std::vector<Entry> entries_;
};

// True when `bytes` start like a zip archive (local file header or empty-archive end record).
bool LooksLikeZip(std::string_view bytes);

enum class Style {
  kPlain,  // sizes and CRC in the local headers, no padding (what zipfile / numpy.savez write)
  // What torch.save writes (PyTorchStreamWriter on miniz): DOS time 0, general-purpose flags 0x0808 with data
  // descriptors after each member, member data aligned to 64 bytes with an "FB" extra field padded with 'Z',
  // and ZIP64 end records before the classic end record.
  kTorch,
};

class Writer {
 public:
  explicit Writer(Style style = Style::kPlain) : style_(style) {}
  // Appends a member; `deflate` only for Style::kPlain.
  void Add(const std::string& name, std::string_view data, bool deflate = false);
  // The finished archive (central directory and end records appended); the writer is left empty.
  std::string Finish();

 private:
  Style style_;
  std::string out_;
  std::vector<Entry> entries_;
};

}  // namespace vpr::zip
