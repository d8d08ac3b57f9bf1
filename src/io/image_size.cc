#include "io/image_size.h"

#include <cctype>
#include <fstream>
#include <string>

#include "util/error.h"

namespace vpr {
namespace {

int Be16(const std::string& b, size_t i) {
  return (static_cast<unsigned char>(b[i]) << 8) | static_cast<unsigned char>(b[i + 1]);
}

// JPEG: markers from SOI until a start-of-frame (C0-CF except C4 DHT, C8 JPG, CC DAC): height, width.
bool JpegSize(std::ifstream& f, ImageSize* out) {
  std::string seg(2, '\0');
  while (f.read(seg.data(), 2)) {
    if (static_cast<unsigned char>(seg[0]) != 0xFF) return false;
    const int marker = static_cast<unsigned char>(seg[1]);
    if (marker == 0xFF) {  // fill byte
      f.seekg(-1, std::ios::cur);
      continue;
    }
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // no length
    if (marker == 0xD9 || marker == 0xDA) return false;  // end of image / start of scan before any frame
    std::string len(2, '\0');
    if (!f.read(len.data(), 2)) return false;
    const int n = Be16(len, 0);
    if (n < 2) return false;
    std::string body(static_cast<size_t>(n - 2), '\0');
    if (!f.read(body.data(), n - 2)) return false;
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (body.size() < 5) return false;
      out->height = Be16(body, 1);
      out->width = Be16(body, 3);
      return true;
    }
  }
  return false;
}

// PNM: "P5"/"P6"/"P2"/"P3", whitespace and comments, width, height.
bool PnmSize(std::ifstream& f, ImageSize* out) {
  int values[2] = {0, 0};
  for (int& v : values) {
    int c = f.get();
    while (c != EOF && (std::isspace(c) || c == '#')) {
      if (c == '#')
        while (c != EOF && c != '\n') c = f.get();
      c = f.get();
    }
    if (c == EOF || !std::isdigit(c)) return false;
    while (c != EOF && std::isdigit(c)) {
      v = v * 10 + (c - '0');
      if (v > 1 << 24) return false;
      c = f.get();
    }
  }
  out->width = values[0];
  out->height = values[1];
  return true;
}

}  // namespace

ImageSize ReadImageSize(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowInput("image '{}' does not exist (its size is needed)", path.string());
  std::ifstream f(path, std::ios::binary);
  std::string head(8, '\0');
  if (!f || !f.read(head.data(), 8))
    ThrowInput("image '{}': cannot read its header ({} bytes; expected a JPEG, PNG or PNM file)", path.string(),
               fs::file_size(path, ec));
  ImageSize s;
  bool ok = false;
  std::string kind;
  if (static_cast<unsigned char>(head[0]) == 0xFF && static_cast<unsigned char>(head[1]) == 0xD8) {
    kind = "JPEG";
    f.seekg(2);
    ok = JpegSize(f, &s);
  } else if (head == std::string("\x89PNG\r\n\x1a\n", 8)) {
    kind = "PNG";
    std::string ihdr(16, '\0');
    ok = f.read(ihdr.data(), 16) && ihdr.compare(4, 4, "IHDR") == 0;
    if (ok) {
      const auto u32 = [&](size_t i) {
        return (static_cast<uint32_t>(static_cast<unsigned char>(ihdr[i])) << 24) |
               (static_cast<uint32_t>(static_cast<unsigned char>(ihdr[i + 1])) << 16) |
               (static_cast<uint32_t>(static_cast<unsigned char>(ihdr[i + 2])) << 8) |
               static_cast<uint32_t>(static_cast<unsigned char>(ihdr[i + 3]));
      };
      const uint32_t w = u32(8), h = u32(12);
      ok = w <= (1u << 24) && h <= (1u << 24);
      s.width = static_cast<int>(w);
      s.height = static_cast<int>(h);
    }
  } else if (head[0] == 'P' && (head[1] == '2' || head[1] == '3' || head[1] == '5' || head[1] == '6')) {
    kind = "PNM";
    f.seekg(2);
    ok = PnmSize(f, &s);
  } else {
    ThrowInput("image '{}': not a JPEG, PNG or PNM file (its size is needed)", path.string());
  }
  if (!ok || s.width < 1 || s.height < 1)
    ThrowInput("image '{}': no image size in its {} header (found {}x{})", path.string(), kind, s.width, s.height);
  return s;
}

}  // namespace vpr
