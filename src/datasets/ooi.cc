#include "datasets/ooi.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>

#include "io/npy.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

std::array<int, 2> SizeOf(const YAML::Node& n, const std::string& what) {
  if (!n.IsSequence() || n.size() != 2) ThrowInput("{}: expected [width, height]", what);
  const int w = n[0].as<int>(), h = n[1].as<int>();
  if (w <= 0 || h <= 0) ThrowInput("{}: [{}, {}] is not a positive size", what, w, h);
  return {w, h};
}

ImageRef RefOf(const YAML::Node& n) {
  ImageRef r;
  const std::string s = n.as<std::string>();
  const bool digits = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (digits && n.Tag() != "!") {
    r.index = std::stoll(s);
  } else {
    r.is_name = true;
    r.name = s;
  }
  return r;
}

// Netpbm header tokens, skipping comments.
struct PnmReader {
  const std::string& s;
  size_t p = 0;
  std::string Token() {
    for (;;) {
      while (p < s.size() && std::isspace(static_cast<unsigned char>(s[p]))) ++p;
      if (p < s.size() && s[p] == '#') {
        while (p < s.size() && s[p] != '\n') ++p;
        continue;
      }
      break;
    }
    const size_t b = p;
    while (p < s.size() && !std::isspace(static_cast<unsigned char>(s[p]))) ++p;
    return s.substr(b, p - b);
  }
};

}  // namespace

std::vector<uint8_t> RasteriseBox(const std::array<double, 4>& b, int ann_w, int ann_h, int w, int h) {
  std::vector<uint8_t> m(static_cast<size_t>(w) * h, 0);
  const double sx = static_cast<double>(ann_w) / w, sy = static_cast<double>(ann_h) / h;
  for (int y = 0; y < h; ++y) {
    const double v = (y + 0.5) * sy;
    if (v < b[1] || v >= b[3]) continue;
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5) * sx;
      if (u >= b[0] && u < b[2]) m[static_cast<size_t>(y) * w + x] = 1;
    }
  }
  return m;
}

std::vector<uint8_t> RasterisePolygon(const std::vector<std::array<double, 2>>& poly, int ann_w, int ann_h, int w,
                                      int h) {
  std::vector<uint8_t> m(static_cast<size_t>(w) * h, 0);
  const double sx = static_cast<double>(ann_w) / w, sy = static_cast<double>(ann_h) / h;
  const size_t n = poly.size();
  for (int y = 0; y < h; ++y) {
    const double v = (y + 0.5) * sy;
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5) * sx;
      // Even-odd crossing test; the half-open edge rule counts a vertex once.
      bool inside = false;
      for (size_t i = 0, j = n - 1; i < n; j = i++) {
        const double xi = poly[i][0], yi = poly[i][1], xj = poly[j][0], yj = poly[j][1];
        if ((yi > v) != (yj > v) && u < (xj - xi) * (v - yi) / (yj - yi) + xi) inside = !inside;
      }
      if (inside) m[static_cast<size_t>(y) * w + x] = 1;
    }
  }
  return m;
}

std::vector<uint8_t> ResampleMask(const std::vector<uint8_t>& src, int src_w, int src_h, int w, int h) {
  std::vector<uint8_t> m(static_cast<size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    const int sy = static_cast<int>(static_cast<int64_t>(y) * src_h / h);
    for (int x = 0; x < w; ++x) {
      const int sx = static_cast<int>(static_cast<int64_t>(x) * src_w / w);
      m[static_cast<size_t>(y) * w + x] = src[static_cast<size_t>(sy) * src_w + sx] ? 1 : 0;
    }
  }
  return m;
}

std::vector<uint8_t> ReadMaskFile(const fs::path& file, int* width, int* height) {
  if (!PathExists(file)) ThrowInput("mask file {} does not exist", file.string());
  const std::string ext = ToLower(file.extension().string());
  if (ext == ".npy") {
    const py::NdArray a = LoadNpy(file);
    if (a.shape.size() != 2) ThrowInput("mask file {}: expected a 2-D array, found {} dimensions", file.string(), a.shape.size());
    const std::vector<double> v = a.ToDoubles(file.string());
    *height = static_cast<int>(a.shape[0]);
    *width = static_cast<int>(a.shape[1]);
    std::vector<uint8_t> m(v.size());
    for (size_t i = 0; i < v.size(); ++i) m[i] = v[i] != 0.0;
    return m;
  }
  if (ext != ".pgm" && ext != ".pbm" && ext != ".pnm")
    ThrowInput("mask file {}: unsupported format (use .npy, .pgm or .pbm)", file.string());
  const std::string s = ReadFile(file);
  PnmReader r{s};
  const std::string magic = r.Token();
  if (magic != "P1" && magic != "P2" && magic != "P4" && magic != "P5")
    ThrowInput("mask file {}: '{}' is not a PBM/PGM magic number (P1, P2, P4, P5)", file.string(), magic);
  const int w = static_cast<int>(ParseInt(r.Token(), file.string() + " width"));
  const int h = static_cast<int>(ParseInt(r.Token(), file.string() + " height"));
  int maxval = 1;
  if (magic == "P2" || magic == "P5") maxval = static_cast<int>(ParseInt(r.Token(), file.string() + " maxval"));
  if (w <= 0 || h <= 0) ThrowInput("mask file {}: bad size {}x{}", file.string(), w, h);
  std::vector<uint8_t> m(static_cast<size_t>(w) * h, 0);
  const size_t n = m.size();
  if (magic == "P1" || magic == "P2") {
    for (size_t i = 0; i < n; ++i) {
      std::string t;
      if (magic == "P1") {
        // P1 samples may be written without separators.
        while (r.p < s.size() && (std::isspace(static_cast<unsigned char>(s[r.p])) || s[r.p] == '#')) {
          if (s[r.p] == '#')
            while (r.p < s.size() && s[r.p] != '\n') ++r.p;
          else
            ++r.p;
        }
        if (r.p >= s.size()) ThrowInput("mask file {}: {} of {} samples", file.string(), i, n);
        t = s.substr(r.p++, 1);
      } else {
        t = r.Token();
      }
      if (t.empty()) ThrowInput("mask file {}: {} of {} samples", file.string(), i, n);
      m[i] = ParseInt(t, file.string()) != 0;
    }
  } else {
    size_t p = r.p + 1;  // one whitespace byte after the header
    if (magic == "P4") {
      const size_t row = (static_cast<size_t>(w) + 7) / 8;
      if (s.size() < p + row * h) ThrowInput("mask file {}: truncated data", file.string());
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          m[static_cast<size_t>(y) * w + x] = (static_cast<uint8_t>(s[p + y * row + x / 8]) >> (7 - x % 8)) & 1;
    } else {
      const size_t bytes = maxval < 256 ? 1 : 2;
      if (s.size() < p + n * bytes) ThrowInput("mask file {}: truncated data", file.string());
      for (size_t i = 0; i < n; ++i) {
        const unsigned v = bytes == 1 ? static_cast<uint8_t>(s[p + i])
                                      : (static_cast<unsigned>(static_cast<uint8_t>(s[p + 2 * i])) << 8) |
                                            static_cast<uint8_t>(s[p + 2 * i + 1]);
        m[i] = v != 0;
      }
    }
  }
  *width = w;
  *height = h;
  return m;
}

void WritePgmMask(const fs::path& file, const std::vector<uint8_t>& mask, int width, int height) {
  std::string s = fmt::format("P5\n{} {}\n255\n", width, height);
  for (uint8_t v : mask) s += static_cast<char>(v ? 255 : 0);
  if (!file.parent_path().empty()) fs::create_directories(file.parent_path());
  // A fixture writer: a plain write (no fsync), fixtures can have thousands of files.
  std::ofstream(file, std::ios::binary) << s;
}

std::vector<OoiAnnotation> ReadOoiAnnotations(const fs::path& file, int image_w, int image_h, int sam_w, int sam_h) {
  if (!PathExists(file)) ThrowInput("OOI annotation file {} does not exist", file.string());
  YAML::Node root;
  try {
    root = YAML::Load(ReadFile(file));
  } catch (const YAML::Exception& e) {
    ThrowInput("OOI annotation file {}: {}", file.string(), e.what());
  }
  const std::string f = file.string();
  if (!root.IsMap()) ThrowInput("{}: expected a mapping with `format` and `objects`", f);
  const std::string format = root["format"] ? root["format"].as<std::string>() : "";
  if (format != "vprbench-ooi/1") ThrowInput("{}: format is '{}', expected 'vprbench-ooi/1'", f, format);
  auto resolution = [&](const YAML::Node& n, const std::string& what) -> std::array<int, 2> {
    if (!n) return {image_w, image_h};
    if (n.IsScalar()) {
      const std::string v = n.as<std::string>();
      if (v == "image") return {image_w, image_h};
      if (v == "sam") return {sam_w, sam_h};
      ThrowInput("{}: '{}' is not image, sam or [W, H]", what, v);
    }
    return SizeOf(n, what);
  };
  const std::array<int, 2> def = resolution(root["coordinates"], f + ": coordinates");
  const YAML::Node objs = root["objects"];
  if (!objs || !objs.IsSequence()) ThrowInput("{}: `objects` must be a list", f);
  std::vector<OoiAnnotation> out;
  std::set<std::string> ids;
  for (size_t i = 0; i < objs.size(); ++i) {
    const YAML::Node o = objs[i];
    std::string w = fmt::format("{}: objects[{}]", f, i);
    OoiAnnotation a;
    if (!o["id"] || !o["image"]) ThrowInput("{}: needs `id` and `image`", w);
    a.id = o["id"].as<std::string>();
    w += " (" + a.id + ")";
    if (!ids.insert(a.id).second) ThrowInput("{}: duplicate id", w);
    a.image = o["image"].as<std::string>();
    const auto size = o["size"] ? resolution(o["size"], w + ".size") : def;
    a.ann_width = size[0];
    a.ann_height = size[1];
    const int shapes = (o["box"] ? 1 : 0) + (o["polygon"] ? 1 : 0) + (o["mask"] ? 1 : 0);
    if (shapes != 1) ThrowInput("{}: needs exactly one of box, polygon or mask (found {})", w, shapes);
    if (o["box"]) {
      a.shape = "box";
      const YAML::Node b = o["box"];
      if (!b.IsSequence() || b.size() != 4) ThrowInput("{}.box: expected [x1, y1, x2, y2]", w);
      for (int k = 0; k < 4; ++k) a.box[k] = b[k].as<double>();
      if (!(a.box[2] > a.box[0] && a.box[3] > a.box[1])) ThrowInput("{}.box: x2 > x1 and y2 > y1 expected", w);
    } else if (o["polygon"]) {
      a.shape = "polygon";
      const YAML::Node p = o["polygon"];
      if (!p.IsSequence() || p.size() < 3) ThrowInput("{}.polygon: expected at least 3 [x, y] points", w);
      for (size_t k = 0; k < p.size(); ++k) {
        if (!p[k].IsSequence() || p[k].size() != 2) ThrowInput("{}.polygon[{}]: expected [x, y]", w, k);
        a.polygon.push_back({p[k][0].as<double>(), p[k][1].as<double>()});
      }
    } else {
      a.shape = "mask";
      fs::path m = o["mask"].as<std::string>();
      a.mask_file = m.is_absolute() ? m : file.parent_path() / m;
    }
    if (const YAML::Node p = o["positives"]) {
      if (!p.IsSequence()) ThrowInput("{}.positives: expected a list of database names or indices", w);
      for (const auto& e : p) a.positives.push_back(RefOf(e));
    }
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace vpr
