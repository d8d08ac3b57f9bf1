#include "aggregate/vocabulary.h"

#include <cblas.h>

#include <cmath>

#include "io/torch_pt.h"
#include "util/error.h"

namespace vpr {

void NormalizeRowsF(float* x, int64_t rows, int64_t cols, double eps) {
  for (int64_t r = 0; r < rows; ++r) {
    float* row = x + r * cols;
    // Eight partial sums, so the compiler vectorises the float64 accumulation (one chain of dependent adds
    // was most of the assignment's time); the float32 norm is the same up to float64 rounding.
    double part[8] = {};
    int64_t c = 0;
    for (; c + 8 <= cols; c += 8)
      for (int j = 0; j < 8; ++j) part[j] += static_cast<double>(row[c + j]) * row[c + j];
    double s = ((part[0] + part[1]) + (part[2] + part[3])) + ((part[4] + part[5]) + (part[6] + part[7]));
    for (; c < cols; ++c) s += static_cast<double>(row[c]) * row[c];
    const float n = static_cast<float>(std::max(std::sqrt(s), eps));
    for (int64_t c = 0; c < cols; ++c) row[c] /= n;
  }
}

void NormalizeRowsD(double* x, int64_t rows, int64_t cols, double eps) {
  for (int64_t r = 0; r < rows; ++r) {
    double* row = x + r * cols;
    double s = 0;
    for (int64_t c = 0; c < cols; ++c) s += row[c] * row[c];
    const double n = std::max(std::sqrt(s), eps);
    for (int64_t c = 0; c < cols; ++c) row[c] /= n;
  }
}

Vocabulary Vocabulary::FromCenters(std::vector<float> centers, int num_clusters, int dim, fs::path source) {
  if (num_clusters < 1 || dim < 1)
    ThrowInput("vocabulary '{}' is [{}, {}]: it needs at least one centre of at least one dimension", source.string(),
               num_clusters, dim);
  VPR_CHECK(centers.size() == static_cast<size_t>(num_clusters) * dim, "vocabulary buffer has {} values, expected {}x{}",
            centers.size(), num_clusters, dim);
  Vocabulary v;
  v.num_clusters = num_clusters;
  v.dim = dim;
  v.source = std::move(source);
  for (size_t i = 0; i < centers.size(); ++i)
    if (!std::isfinite(centers[i]))
      ThrowInput("vocabulary '{}': centre {} has a non-finite value at dimension {}", v.source.string(),
                 i / dim, i % dim);
  v.centers = std::move(centers);
  v.normalized = v.centers;
  NormalizeRowsF(v.normalized.data(), num_clusters, dim);
  return v;
}

Vocabulary Vocabulary::Load(const fs::path& path) {
  const TorchTensor t = LoadTorchTensor(path);
  if (t.shape.size() != 2)
    ThrowInput("vocabulary '{}' has shape [{}], expected [C, D] (e.g. [32, 1536])", path.string(),
               fmt::join(t.shape, ", "));
  return FromCenters(t.data, static_cast<int>(t.shape[0]), static_cast<int>(t.shape[1]), path);
}

AssignedFeatures AssignFeatures(const FeatureGrid& grid, const Vocabulary& vocab) {
  if (grid.dim != vocab.dim)
    ThrowInput("features of image '{}' have D={}, but the vocabulary '{}' has D={}", grid.image, grid.dim,
               vocab.source.string(), vocab.dim);
  AssignedFeatures a;
  a.num_patches = grid.h * grid.w;
  a.dim = grid.dim;
  a.num_clusters = vocab.num_clusters;
  const int N = a.num_patches, D = a.dim, C = a.num_clusters;
  a.features = grid.data;
  NormalizeRowsF(a.features.data(), N, D);
  std::vector<float> sims(static_cast<size_t>(N) * C);
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, N, C, D, 1.0f, a.features.data(), D, vocab.normalized.data(),
              D, 0.0f, sims.data(), C);
  a.labels.resize(N);
  a.residuals.resize(static_cast<size_t>(N) * D);
  for (int p = 0; p < N; ++p) {
    const float* s = sims.data() + static_cast<size_t>(p) * C;
    int best = 0;
    for (int k = 1; k < C; ++k)
      if (s[k] > s[best]) best = k;
    a.labels[p] = best;
    const float* f = a.features.data() + static_cast<size_t>(p) * D;
    const float* c = vocab.centers.data() + static_cast<size_t>(best) * D;
    float* r = a.residuals.data() + static_cast<size_t>(p) * D;
    for (int d = 0; d < D; ++d) r[d] = f[d] - c[d];
  }
  return a;
}

}  // namespace vpr
