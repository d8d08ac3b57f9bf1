#include "aggregate/vocab_build.h"

#include <algorithm>
#include <cmath>

#include "io/caches.h"
#include "io/torch_pt.h"
#include "util/error.h"
#include "util/splitmix.h"
#include "util/thread_pool.h"

namespace vpr {
namespace {

// One image to read and which of its patches to keep.
struct Pick {
  size_t source = 0;
  std::string image;
  int stride = 1;            // spatial subsample [::stride, ::stride]
  int64_t first_row = 0;     // index of its first kept row among all candidate rows
  int64_t rows = 0;
};

int64_t Kept(int64_t n, int stride) { return (n + stride - 1) / stride; }

}  // namespace

void VocabularyBuildOptions::Check() const {
  if (clusters < 1) ThrowConfig("vocabulary clusters = {}: expected >= 1 (the paper uses 32)", clusters);
  if (iterations < 1) ThrowConfig("vocabulary iterations = {}: expected >= 1", iterations);
  if (max_samples < 0) ThrowConfig("vocabulary max_samples = {}: expected >= 0 (0 = all rows)", max_samples);
  if (!(map_image_fraction > 0 && map_image_fraction <= 1))
    ThrowConfig("vocabulary map_image_fraction = {}: expected (0, 1]", map_image_fraction);
  if (map_spatial_stride < 1) ThrowConfig("vocabulary map_spatial_stride = {}: expected >= 1", map_spatial_stride);
}

VocabularyRows CollectVocabularyRows(const std::vector<VocabularySource>& sources, const VocabularyBuildOptions& o) {
  o.Check();
  if (sources.empty()) ThrowConfig("vocabulary: no feature source given");
  std::vector<FeatureCache> caches;
  std::vector<Pick> picks;
  int dim = 0;
  int64_t candidates = 0;
  for (size_t si = 0; si < sources.size(); ++si) {
    const VocabularySource& src = sources[si];
    if (src.image_step < 1) ThrowConfig("vocabulary source '{}': image_step {} must be >= 1", src.features.string(), src.image_step);
    caches.emplace_back(src.features);
    std::vector<std::string> names = src.images.empty() ? caches.back().ImageNames() : src.images;
    std::vector<std::string> stepped;
    for (size_t i = 0; i < names.size(); i += static_cast<size_t>(src.image_step)) stepped.push_back(names[i]);
    if (stepped.empty()) ThrowInput("vocabulary source '{}' has no images", src.features.string());
    int stride = 1;
    if (src.map_rule && static_cast<int64_t>(stepped.size()) > o.map_image_threshold) {
      const auto k = static_cast<int64_t>(std::floor(o.map_image_fraction * static_cast<double>(stepped.size())));
      SplitMix rng(o.seed, "map-vocabulary-images", si);
      std::vector<int64_t> idx = rng.Sample(static_cast<int64_t>(stepped.size()), std::max<int64_t>(k, 1));
      std::sort(idx.begin(), idx.end());
      std::vector<std::string> chosen;
      for (int64_t i : idx) chosen.push_back(stepped[i]);
      stepped = std::move(chosen);
      stride = o.map_spatial_stride;
    }
    for (const std::string& name : stepped) {
      const auto shape = caches.back().Shape(name);  // [D, h, w]
      if (dim == 0) dim = static_cast<int>(shape[0]);
      if (shape[0] != dim)
        ThrowInput("vocabulary: features of image '{}' in '{}' have D={}, expected D={} (as the first source)", name,
                   src.features.string(), shape[0], dim);
      Pick p{si, name, stride, candidates, Kept(shape[1], stride) * Kept(shape[2], stride)};
      candidates += p.rows;
      picks.push_back(std::move(p));
    }
  }
  // Which candidate rows to keep (all, or a seeded uniform sample of max_samples), ascending.
  std::vector<int64_t> keep;
  const bool subsample = o.max_samples > 0 && o.max_samples < candidates;
  if (subsample) {
    SplitMix rng(o.seed, "vocabulary-rows");
    keep = rng.Sample(candidates, o.max_samples);
    std::sort(keep.begin(), keep.end());
  }
  VocabularyRows out;
  out.dim = dim;
  out.images = static_cast<int64_t>(picks.size());
  out.rows.reserve(static_cast<size_t>(subsample ? o.max_samples : candidates) * dim);
  size_t next = 0;  // position in keep
  for (const Pick& p : picks) {
    if (subsample && (next >= keep.size() || keep[next] >= p.first_row + p.rows)) continue;
    const FeatureGrid g = caches[p.source].Read(p.image, 0, 0, dim);
    int64_t row = p.first_row;
    for (int y = 0; y < g.h; y += p.stride)
      for (int x = 0; x < g.w; x += p.stride, ++row) {
        if (subsample) {
          if (next >= keep.size() || keep[next] != row) continue;
          ++next;
        }
        const float* f = g.patch(static_cast<size_t>(y) * g.w + x);
        out.rows.insert(out.rows.end(), f, f + dim);
      }
  }
  NormalizeRowsF(out.rows.data(), out.count(), dim);
  return out;
}

Vocabulary BuildVocabulary(const std::vector<VocabularySource>& sources, const VocabularyBuildOptions& o,
                           KMeansResult* fit) {
  const VocabularyRows rows = CollectVocabularyRows(sources, o);
  if (rows.count() < o.clusters)
    ThrowInput("vocabulary: {} feature rows from {} images are fewer than the {} clusters asked for", rows.count(),
               rows.images, o.clusters);
  KMeansResult km = CosineKMeans(rows.rows.data(), static_cast<size_t>(rows.count()), rows.dim, o.clusters,
                                 o.iterations, o.seed, ResolveThreads(o.threads));
  Vocabulary v = Vocabulary::FromCenters(km.centres, o.clusters, rows.dim);
  if (fit) *fit = std::move(km);
  return v;
}

void SaveVocabulary(const Vocabulary& v, const fs::path& path) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  const fs::path tmp = path.string() + ".tmp";
  SaveTorchTensor(tmp, {v.num_clusters, v.dim}, v.centers);
  fs::rename(tmp, path);
}

}  // namespace vpr
