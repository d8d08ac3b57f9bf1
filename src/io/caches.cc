#include "io/caches.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "util/error.h"
#include "util/natsort.h"

namespace vpr {

// ---------------- masks ----------------

MaskCache::MaskCache(const fs::path& path) : file_(h5::File::OpenRead(path)) {}

std::vector<std::string> MaskCache::ImageNames() const {
  std::vector<std::string> names = file_.List("/");
  NaturalSort(names);
  return names;
}

bool MaskCache::Has(const std::string& image) const { return file_.IsGroup(image); }

size_t MaskCache::CountMasks(const std::string& image) const {
  const std::string g = image + "/masks";
  if (!file_.IsGroup(image)) ThrowInput("image '{}' not found in mask cache '{}'", image, path().string());
  if (!file_.Exists(g)) return 0;
  return file_.List(g).size();
}

namespace {

// A mask whose bytes are read with pread(2) once the HDF5 lock is released.
struct RawMask {
  std::string path;
  uint64_t offset = 0, bytes = 0;
  uint8_t* dst = nullptr;
  h5::DatasetInfo info;
};

bool IsByteMaskType(const h5::DatasetInfo& info) {
  const h5::TypeClass c = info.type_class;
  return info.type_size == 1 &&
         (c == h5::TypeClass::kEnum || c == h5::TypeClass::kInteger || c == h5::TypeClass::kBitfield);
}

}  // namespace

ImageMasks MaskCache::Read(const std::string& image, bool with_meta, int expected_h, int expected_w) const {
  ImageMasks out;
  out.image = image;
  std::vector<RawMask> raw;
  {
    std::lock_guard<std::recursive_mutex> lock(h5::Lock());
    if (!file_.IsGroup(image)) ThrowInput("image '{}' not found in mask cache '{}' (no group '/{}')", image,
                                          path().string(), image);
    const std::string g = image + "/masks";
    h5::Id group;
    // An image that SAM found nothing in has no masks group, or an empty one: zero segments.
    if (file_.Exists(g)) {
      group = file_.OpenGroup(g);
      out.keys = file_.List(group, g);
      NaturalSort(out.keys);
    }
    out.height = expected_h;
    out.width = expected_w;
    for (size_t s = 0; s < out.keys.size(); ++s) {
      const std::string p = g + "/" + out.keys[s] + "/segmentation";
      const h5::Id d = file_.OpenDatasetIn(group, out.keys[s] + "/segmentation", p);
      const h5::DatasetInfo info = file_.Info(d, p);
      CheckMaskShape(info, p, s, out, expected_h, expected_w);
      if (s == 0) out.bits.resize(out.keys.size() * static_cast<size_t>(out.height) * out.width);
      uint8_t* dst = out.bits.data() + s * static_cast<size_t>(out.height) * out.width;
      const h5::RawLayout layout = IsByteMaskType(info) ? file_.Locate(d, info) : h5::RawLayout{};
      if (layout.usable() && layout.chunk.empty())
        raw.push_back({p, layout.offsets[0], layout.piece_bytes, dst, info});
      else
        file_.ReadBoolsInto(d, p, dst, info);  // chunked, compact or filtered masks; names a non-boolean type
      if (with_meta) out.meta.push_back(ReadMeta(g + "/" + out.keys[s] + "/"));
    }
  }
  // Outside the lock: other threads may use libhdf5 while these bytes are copied.
  for (const RawMask& m : raw) {
    file_.ReadRaw(m.offset, m.bytes, m.dst, m.path);
    h5::BoolsFromRaw(m.dst, m.bytes, m.info);
  }
  return out;
}

void MaskCache::CheckMaskShape(const h5::DatasetInfo& info, const std::string& p, size_t s, ImageMasks& out,
                               int expected_h, int expected_w) const {
  if (info.dims.size() != 2)
    ThrowInput("mask '{}' of image '{}' in '{}' has shape {}, expected a 2-D [H, W] mask", p, out.image,
               path().string(), info.Describe());
  const int h = static_cast<int>(info.dims[0]), w = static_cast<int>(info.dims[1]);
  if (s == 0 && out.height == 0) {
    out.height = h;
    out.width = w;
  }
  if (h != out.height || w != out.width) {
    if (expected_h > 0)
      ThrowInput("mask {} of image '{}' in '{}' is {}x{} (HxW), expected the configured SAM size {}x{}",
                 out.keys[s], out.image, path().string(), h, w, expected_h, expected_w);
    ThrowInput("mask {} of image '{}' in '{}' is {}x{} (HxW) but mask {} is {}x{}", out.keys[s], out.image,
               path().string(), h, w, out.keys[0], out.height, out.width);
  }
}

MaskMeta MaskCache::ReadMeta(const std::string& base) const {
  MaskMeta m;
  auto scalar = [&](const char* name) {
    const std::string q = base + name;
    if (!file_.IsDataset(q)) return 0.0;
    const auto v = file_.ReadDoubles(q);
    return v.empty() ? 0.0 : v[0];
  };
  auto fill = [&](const char* name, double* dst, size_t n) {
    const std::string q = base + name;
    if (!file_.IsDataset(q)) return;
    const auto v = file_.ReadDoubles(q);
    if (v.size() != n) ThrowInput("'{}' in '{}' has {} values, expected {}", q, path().string(), v.size(), n);
    std::copy(v.begin(), v.end(), dst);
  };
  m.area = static_cast<int64_t>(scalar("area"));
  m.predicted_iou = scalar("predicted_iou");
  m.stability_score = scalar("stability_score");
  fill("bbox", m.bbox.data(), 4);
  fill("point_coords", m.point_coords.data(), 2);
  fill("crop_box", m.crop_box.data(), 4);
  return m;
}

MaskCacheWriter::MaskCacheWriter(const fs::path& path) : file_(h5::File::Create(path)) {}

MaskMeta DeriveMaskMeta(const uint8_t* mask, int h, int w) {
  MaskMeta m;
  int r0 = h, r1 = -1, c0 = w, c1 = -1;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      if (mask[r * w + c]) {
        ++m.area;
        r0 = std::min(r0, r);
        r1 = std::max(r1, r);
        c0 = std::min(c0, c);
        c1 = std::max(c1, c);
      }
  if (m.area > 0) {
    m.bbox = {double(c0), double(r0), double(c1 - c0), double(r1 - r0)};
    // A point inside the mask: the first on pixel at or after the bbox centre in raster order.
    const int rc = (r0 + r1) / 2, cc = (c0 + c1) / 2;
    bool found = false;
    for (int r = rc; r <= r1 && !found; ++r)
      for (int c = (r == rc ? cc : c0); c <= c1 && !found; ++c)
        if (mask[r * w + c]) {
          m.point_coords = {double(c), double(r)};
          found = true;
        }
    if (!found) m.point_coords = {double(c0), double(r0)};
  }
  m.predicted_iou = 0.95;
  m.stability_score = 0.97;
  m.crop_box = {0, 0, double(w), double(h)};
  return m;
}

void MaskCacheWriter::Add(const std::string& image, int h, int w, const std::vector<uint8_t>& bits,
                          const std::vector<MaskMeta>& meta) {
  const size_t plane = static_cast<size_t>(h) * w;
  VPR_CHECK(bits.size() % plane == 0, "mask buffer of '{}' is not a multiple of {}x{}", image, h, w);
  const size_t S = bits.size() / plane;
  VPR_CHECK(meta.empty() || meta.size() == S, "{} masks but {} meta records for '{}'", S, meta.size(), image);
  file_.CreateGroup(image + "/masks");
  for (size_t s = 0; s < S; ++s) {
    const uint8_t* m = bits.data() + s * plane;
    const MaskMeta mm = meta.empty() ? DeriveMaskMeta(m, h, w) : meta[s];
    // SAM never writes empty masks (SPEC 1.1); the writer keeps that invariant.
    VPR_CHECK(mm.area > 0 || !meta.empty(), "mask {} of '{}' is empty; SAM caches never hold empty masks", s, image);
    const std::string g = image + "/masks/" + std::to_string(s) + "/";
    file_.WriteBoolEnum(g + "segmentation", {h, w}, m);
    file_.WriteInt64s(g + "area", {}, &mm.area);
    const int64_t bbox[4] = {int64_t(mm.bbox[0]), int64_t(mm.bbox[1]), int64_t(mm.bbox[2]), int64_t(mm.bbox[3])};
    file_.WriteInt64s(g + "bbox", {4}, bbox);
    file_.WriteDoubles(g + "predicted_iou", {}, &mm.predicted_iou);
    file_.WriteDoubles(g + "point_coords", {1, 2}, mm.point_coords.data());
    file_.WriteDoubles(g + "stability_score", {}, &mm.stability_score);
    const int64_t crop[4] = {int64_t(mm.crop_box[0]), int64_t(mm.crop_box[1]), int64_t(mm.crop_box[2]),
                             int64_t(mm.crop_box[3])};
    file_.WriteInt64s(g + "crop_box", {4}, crop);
  }
}

// ---------------- features ----------------

FeatureCache::FeatureCache(const fs::path& path, std::string dataset_name)
    : dataset_name_(std::move(dataset_name)), file_(h5::File::OpenRead(path)) {}

std::vector<std::string> FeatureCache::ImageNames() const {
  std::vector<std::string> names = file_.List("/");
  NaturalSort(names);
  return names;
}

bool FeatureCache::Has(const std::string& image) const { return file_.IsDataset(image + "/" + dataset_name_); }

std::array<int64_t, 3> FeatureCache::Shape(const std::string& image) const {
  std::lock_guard<std::recursive_mutex> lock(h5::Lock());
  h5::DatasetInfo info;
  (void)OpenChecked(image, &info);
  return {info.dims[1], info.dims[2], info.dims[3]};
}

h5::Id FeatureCache::OpenChecked(const std::string& image, h5::DatasetInfo* info) const {
  const std::string p = image + "/" + dataset_name_;
  if (!file_.IsGroup(image))
    ThrowInput("image '{}' not found in feature cache '{}' (no group '/{}')", image, path().string(), image);
  if (!file_.IsDataset(p)) ThrowInput("dataset '{}' not found in feature cache '{}'", p, path().string());
  h5::Id d = file_.OpenDataset(p);
  *info = file_.Info(d, p);
  if (info->dims.size() != 4 || info->dims[0] != 1)
    ThrowInput("features '{}' in '{}' have shape {}, expected [1, D, h, w] (NCHW)", p, path().string(),
               info->Describe());
  if (info->type_class != h5::TypeClass::kFloat)
    ThrowInput("features '{}' in '{}' are {}, expected float32", p, path().string(), info->Describe());
  return d;
}

namespace {

bool AllFinite(const float* x, size_t n) {
  // Exponent bits all set = Inf or NaN; an integer test the compiler vectorises.
  uint32_t bad = 0;
  for (size_t k = 0; k < n; ++k) {
    uint32_t b;
    std::memcpy(&b, x + k, sizeof b);
    bad |= static_cast<uint32_t>((b & 0x7f800000u) == 0x7f800000u);
  }
  return bad == 0;
}

// Copies one [1, c1, c2, c3] chunk at channel d0, row r0, column c0 into the patch-major grid, clipping the
// chunk at the grid's edges.
void ScatterChunk(const float* chunk, const std::vector<int64_t>& c, int64_t d0, int64_t r0, int64_t c0,
                  const FeatureGrid& g, float* out) {
  const int64_t D = g.dim, nd = std::min<int64_t>(c[1], D - d0), nr = std::min<int64_t>(c[2], g.h - r0),
                nc = std::min<int64_t>(c[3], g.w - c0), plane = c[2] * c[3];
  for (int64_t r = 0; r < nr; ++r)
    for (int64_t col = 0; col < nc; ++col) {
      float* dst = out + ((r0 + r) * g.w + c0 + col) * D + d0;
      const float* src = chunk + r * c[3] + col;
      for (int64_t k = 0; k < nd; ++k) dst[k] = src[k * plane];
    }
}

// Transposes channel-major [D, N] to patch-major [N, D], cache-blocked.
void TransposeToPatchMajor(const float* chw, size_t D, size_t N, float* out) {
  constexpr size_t kTile = 32;
  for (size_t d0 = 0; d0 < D; d0 += kTile)
    for (size_t q0 = 0; q0 < N; q0 += kTile) {
      const size_t d1 = std::min(d0 + kTile, D), q1 = std::min(q0 + kTile, N);
      for (size_t d = d0; d < d1; ++d)
        for (size_t q = q0; q < q1; ++q) out[q * D + d] = chw[d * N + q];
    }
}

}  // namespace

void FeatureCache::ReadChunks(const h5::RawLayout& raw, const std::string& p, FeatureGrid& g) const {
  const std::vector<int64_t>& c = raw.chunk;
  std::vector<float> buf(raw.piece_bytes / sizeof(float));
  size_t k = 0;
  // Chunks come in row-major order of the chunk grid (axis 0 has one chunk: dims[0] = 1).
  for (int64_t d0 = 0; d0 < g.dim; d0 += c[1])
    for (int64_t r0 = 0; r0 < g.h; r0 += c[2])
      for (int64_t c0 = 0; c0 < g.w; c0 += c[3]) {
        file_.ReadRaw(raw.offsets[k++], raw.piece_bytes, buf.data(), p);
        ScatterChunk(buf.data(), c, d0, r0, c0, g, g.data.data());
      }
}

FeatureGrid FeatureCache::Read(const std::string& image, int expected_h, int expected_w, int expected_dim) const {
  const std::string p = image + "/" + dataset_name_;
  FeatureGrid g;
  g.image = image;
  std::vector<float> chw;  // channel-major values when not read chunk by chunk
  h5::RawLayout raw;
  {
    std::lock_guard<std::recursive_mutex> lock(h5::Lock());
    h5::DatasetInfo info;
    const h5::Id d = OpenChecked(image, &info);
    const int64_t D = info.dims[1], h = info.dims[2], w = info.dims[3];
    if (expected_dim > 0 && D != expected_dim)
      ThrowInput("features of image '{}' in '{}' have D={}, but the vocabulary has D={}", image, path().string(), D,
                 expected_dim);
    if (expected_h > 0 && (h != expected_h || w != expected_w))
      ThrowInput("feature grid of image '{}' in '{}' is {}x{} (h x w), expected {}x{} for the configured image size",
                 image, path().string(), h, w, expected_h, expected_w);
    g.h = static_cast<int>(h);
    g.w = static_cast<int>(w);
    g.dim = static_cast<int>(D);
    // Raw bytes are the values only for native float32 storage; anything else converts through H5Dread.
    if (file_.StoredAs(d, H5T_NATIVE_FLOAT)) raw = file_.Locate(d, info);
    if (!raw.usable()) {
      chw.resize(static_cast<size_t>(info.num_elements()));
      file_.ReadFloatsInto(d, p, chw.data(), info);
    }
  }
  const size_t D = static_cast<size_t>(g.dim), N = static_cast<size_t>(g.h) * g.w;
  g.data.resize(D * N);
  // Outside the lock: pread and the transpose run while other threads use libhdf5.
  if (raw.usable() && !raw.chunk.empty()) {
    ReadChunks(raw, p, g);
  } else {
    if (raw.usable()) {
      chw.resize(D * N);
      file_.ReadRaw(raw.offsets[0], raw.piece_bytes, chw.data(), p);
    }
    TransposeToPatchMajor(chw.data(), D, N, g.data.data());
  }
  if (!AllFinite(g.data.data(), g.data.size())) ThrowNonFinite(g);
  return g;
}

void FeatureCache::ThrowNonFinite(const FeatureGrid& g) const {
  // The first bad value in the file's (channel-major) order, as the message has always named it.
  const size_t N = static_cast<size_t>(g.h) * g.w;
  for (int d = 0; d < g.dim; ++d)
    for (size_t q = 0; q < N; ++q) {
      const float v = g.data[q * g.dim + d];
      if (!std::isfinite(v))
        ThrowInput("features of image '{}' in '{}' contain {} at patch {} (row {}, col {}), channel {}", g.image,
                   path().string(), v, q, q / g.w, q % g.w, d);
    }
  Throw("features of image '{}' in '{}': AllFinite found a non-finite value that std::isfinite did not", g.image,
        path().string());
}

FeatureCacheWriter::FeatureCacheWriter(const fs::path& path) : file_(h5::File::Create(path)) {}

void FeatureCacheWriter::Add(const std::string& image, int h, int w, int dim, const float* patch_major) {
  const size_t N = static_cast<size_t>(h) * w;
  std::vector<float> chw(N * dim);
  for (size_t q = 0; q < N; ++q)
    for (int d = 0; d < dim; ++d) chw[d * N + q] = patch_major[q * dim + d];
  const std::vector<int64_t> dims = {1, dim, h, w};
  file_.WriteFloats(image + "/ift_dino", dims, chw.data(), h5::GuessChunks(dims, sizeof(float)));
}

}  // namespace vpr
