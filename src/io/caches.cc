#include "io/caches.h"

#include <algorithm>
#include <cmath>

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

ImageMasks MaskCache::Read(const std::string& image, bool with_meta, int expected_h, int expected_w) const {
  std::lock_guard<std::recursive_mutex> lock(h5::Lock());
  if (!file_.IsGroup(image)) ThrowInput("image '{}' not found in mask cache '{}' (no group '/{}')", image,
                                        path().string(), image);
  ImageMasks out;
  out.image = image;
  const std::string g = image + "/masks";
  // An image that SAM found nothing in has no masks group, or an empty one: zero segments.
  if (file_.Exists(g)) {
    out.keys = file_.List(g);
    NaturalSort(out.keys);
  }
  out.height = expected_h;
  out.width = expected_w;
  for (size_t s = 0; s < out.keys.size(); ++s) {
    const std::string p = g + "/" + out.keys[s] + "/segmentation";
    const h5::DatasetInfo info = file_.Info(p);
    if (info.dims.size() != 2)
      ThrowInput("mask '{}' of image '{}' in '{}' has shape {}, expected a 2-D [H, W] mask", p, image,
                 path().string(), info.Describe());
    const int h = static_cast<int>(info.dims[0]), w = static_cast<int>(info.dims[1]);
    if (s == 0 && out.height == 0) {
      out.height = h;
      out.width = w;
    }
    if (h != out.height || w != out.width) {
      if (expected_h > 0)
        ThrowInput("mask {} of image '{}' in '{}' is {}x{} (HxW), expected the configured SAM size {}x{}",
                   out.keys[s], image, path().string(), h, w, expected_h, expected_w);
      ThrowInput("mask {} of image '{}' in '{}' is {}x{} (HxW) but mask {} is {}x{}", out.keys[s], image,
                 path().string(), h, w, out.keys[0], out.height, out.width);
    }
    if (s == 0) out.bits.resize(out.keys.size() * static_cast<size_t>(h) * w);
    file_.ReadBoolsInto(p, out.bits.data() + s * static_cast<size_t>(h) * w, info);
    if (with_meta) {
      MaskMeta m;
      const std::string base = g + "/" + out.keys[s] + "/";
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
        if (v.size() != n)
          ThrowInput("'{}' in '{}' has {} values, expected {}", q, path().string(), v.size(), n);
        std::copy(v.begin(), v.end(), dst);
      };
      m.area = static_cast<int64_t>(scalar("area"));
      m.predicted_iou = scalar("predicted_iou");
      m.stability_score = scalar("stability_score");
      fill("bbox", m.bbox.data(), 4);
      fill("point_coords", m.point_coords.data(), 2);
      fill("crop_box", m.crop_box.data(), 4);
      out.meta.push_back(m);
    }
  }
  return out;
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
  const std::string p = image + "/" + dataset_name_;
  if (!file_.IsGroup(image))
    ThrowInput("image '{}' not found in feature cache '{}' (no group '/{}')", image, path().string(), image);
  if (!file_.IsDataset(p)) ThrowInput("dataset '{}' not found in feature cache '{}'", p, path().string());
  const h5::DatasetInfo info = file_.Info(p);
  if (info.dims.size() != 4 || info.dims[0] != 1)
    ThrowInput("features '{}' in '{}' have shape {}, expected [1, D, h, w] (NCHW)", p, path().string(),
               info.Describe());
  if (info.type_class != h5::TypeClass::kFloat)
    ThrowInput("features '{}' in '{}' are {}, expected float32", p, path().string(), info.Describe());
  return {info.dims[1], info.dims[2], info.dims[3]};
}

FeatureGrid FeatureCache::Read(const std::string& image, int expected_h, int expected_w, int expected_dim) const {
  const auto [D, h, w] = Shape(image);
  const std::string p = image + "/" + dataset_name_;
  if (expected_dim > 0 && D != expected_dim)
    ThrowInput("features of image '{}' in '{}' have D={}, but the vocabulary has D={}", image, path().string(), D,
               expected_dim);
  if (expected_h > 0 && (h != expected_h || w != expected_w))
    ThrowInput("feature grid of image '{}' in '{}' is {}x{} (h x w), expected {}x{} for the configured image size",
               image, path().string(), h, w, expected_h, expected_w);
  const size_t N = static_cast<size_t>(h * w);
  std::vector<float> chw(static_cast<size_t>(D) * N);
  file_.ReadFloatsInto(p, chw.data());
  FeatureGrid g;
  g.image = image;
  g.h = static_cast<int>(h);
  g.w = static_cast<int>(w);
  g.dim = static_cast<int>(D);
  g.data.resize(chw.size());
  // Finite check on the contiguous buffer first (cheap), then a cache-blocked transpose to patch-major.
  for (size_t k = 0; k < chw.size(); ++k)
    if (!std::isfinite(chw[k])) {
      const size_t d = k / N, q = k % N;
      ThrowInput("features of image '{}' in '{}' contain {} at patch {} (row {}, col {}), channel {}", image,
                 path().string(), chw[k], q, q / w, q % w, d);
    }
  constexpr size_t kTile = 32;
  for (size_t d0 = 0; d0 < static_cast<size_t>(D); d0 += kTile)
    for (size_t q0 = 0; q0 < N; q0 += kTile) {
      const size_t d1 = std::min<size_t>(d0 + kTile, D), q1 = std::min(q0 + kTile, N);
      for (size_t d = d0; d < d1; ++d)
        for (size_t q = q0; q < q1; ++q) g.data[q * D + d] = chw[d * N + q];
    }
  return g;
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
