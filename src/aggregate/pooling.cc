#include "aggregate/pooling.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>

#include "aggregate/vocabulary.h"
#include "util/error.h"

namespace vpr {
namespace {

// The binary region matrix M as doubles (S x N) and each region's patch count.
std::vector<double> DenseRegions(const RegionSet& regions, std::vector<int64_t>& counts) {
  const int S = regions.rows(), N = regions.cols();
  std::vector<double> M(static_cast<size_t>(S) * N, 0.0);
  counts.assign(S, 0);
  for (int s = 0; s < S; ++s)
    for (int p = 0; p < N; ++p)
      if (regions.Get(s, p)) {
        M[static_cast<size_t>(s) * N + p] = 1.0;
        ++counts[s];
      }
  return M;
}

// out (S x D) = M (S x N) T (N x D), then each row divided by its region's patch count (empty -> 0).
void MeanOverRegions(const RegionSet& regions, const double* T, int dim, double* out) {
  const int S = regions.rows(), N = regions.cols();
  std::fill(out, out + static_cast<size_t>(S) * dim, 0.0);
  if (S == 0 || N == 0) return;
  std::vector<int64_t> counts;
  const std::vector<double> M = DenseRegions(regions, counts);
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, S, dim, N, 1.0, M.data(), N, T, dim, 0.0, out, dim);
  for (int s = 0; s < S; ++s) {
    if (counts[s] == 0) continue;
    const double inv = 1.0 / static_cast<double>(counts[s]);
    for (int d = 0; d < dim; ++d) out[static_cast<size_t>(s) * dim + d] *= inv;
  }
}

void CheckShape(const RegionSet& regions, int num_patches, int dim, const char* who) {
  VPR_CHECK(regions.cols() == num_patches, "{}: regions have {} columns but the feature grid has {} patches", who,
            regions.cols(), num_patches);
  VPR_CHECK(dim > 0, "{}: feature dimension {} must be positive", who, dim);
}

double SignedPow(double x, double p) { return std::copysign(std::pow(std::abs(x), p), x); }

// sign(x)|x|^p by repeated multiplication for small integral p (the default p = 3): N*D calls of pow dominate
// GeM's cost otherwise.
double SignedPowFast(double x, double p, int integral_p) {
  if (integral_p <= 0) return SignedPow(x, p);
  const double a = std::abs(x);
  double r = a;
  for (int i = 1; i < integral_p; ++i) r *= a;
  return std::copysign(r, x);
}

}  // namespace

std::vector<float> NormalizedPatchFeatures(const FeatureGrid& grid) {
  std::vector<float> f = grid.data;
  NormalizeRowsF(f.data(), static_cast<int64_t>(grid.h) * grid.w, grid.dim);
  return f;
}

void SegmentAveragePool(const float* features, int num_patches, int dim, const RegionSet& regions, double* out) {
  CheckShape(regions, num_patches, dim, "SegmentAveragePool");
  const std::vector<double> T(features, features + static_cast<size_t>(num_patches) * dim);
  MeanOverRegions(regions, T.data(), dim, out);
}

std::vector<double> SegmentAveragePool(const std::vector<float>& features, int dim, const RegionSet& regions) {
  std::vector<double> out(static_cast<size_t>(regions.rows()) * dim);
  SegmentAveragePool(features.data(), static_cast<int>(features.size() / dim), dim, regions, out.data());
  return out;
}

std::vector<double> GlobalAveragePool(const std::vector<float>& features, int dim) {
  const int N = static_cast<int>(features.size() / dim);
  RegionSet all(1, N);
  for (int p = 0; p < N; ++p) all.Set(0, p);
  return SegmentAveragePool(features, dim, all);
}

void GemOptions::Check() const {
  if (!std::isfinite(p) || p < 1.0)
    ThrowConfig("aggregation_options.p = {} for gem: expected a finite number >= 1 (1 = average pooling)", p);
}

void GemPool(const float* features, int num_patches, int dim, const RegionSet& regions, const GemOptions& options,
             double* out) {
  options.Check();
  CheckShape(regions, num_patches, dim, "GemPool");
  const int N = num_patches, D = dim;
  const bool clamp = options.negatives == GemNegatives::kClamp;
  // Per-dimension scale of this image: the largest |x| (clamped values for kClamp), so powers stay in (0, 1].
  std::vector<double> scale(D, 0.0);
  for (int q = 0; q < N; ++q)
    for (int d = 0; d < D; ++d) {
      const double x = features[static_cast<size_t>(q) * D + d];
      scale[d] = std::max(scale[d], clamp ? std::max(x, 1e-6) : std::abs(x));
    }
  for (auto& s : scale) s = s > 0 ? s : 1.0;
  const int integral_p = options.p == std::round(options.p) && options.p <= 16 ? static_cast<int>(options.p) : 0;
  std::vector<double> T(static_cast<size_t>(N) * D);
  for (int q = 0; q < N; ++q)
    for (int d = 0; d < D; ++d) {
      const double x = features[static_cast<size_t>(q) * D + d];
      const double v = clamp ? std::max(x, 1e-6) : x;
      T[static_cast<size_t>(q) * D + d] = SignedPowFast(v / scale[d], options.p, integral_p);
    }
  MeanOverRegions(regions, T.data(), D, out);
  const double inv_p = 1.0 / options.p;
  for (int s = 0; s < regions.rows(); ++s)
    for (int d = 0; d < D; ++d) {
      double& o = out[static_cast<size_t>(s) * D + d];
      o = SignedPow(o, inv_p) * scale[d];
    }
}

std::vector<double> GemPool(const std::vector<float>& features, int dim, const RegionSet& regions,
                            const GemOptions& options) {
  std::vector<double> out(static_cast<size_t>(regions.rows()) * dim);
  GemPool(features.data(), static_cast<int>(features.size() / dim), dim, regions, options, out.data());
  return out;
}

std::vector<double> SegmentAveragePoolNaive(const std::vector<float>& features, int dim, const RegionSet& regions) {
  const int S = regions.rows(), N = regions.cols();
  std::vector<double> out(static_cast<size_t>(S) * dim, 0.0);
  for (int s = 0; s < S; ++s) {
    int64_t n = 0;
    for (int p = 0; p < N; ++p) {
      if (!regions.Get(s, p)) continue;
      ++n;
      for (int d = 0; d < dim; ++d) out[static_cast<size_t>(s) * dim + d] += features[static_cast<size_t>(p) * dim + d];
    }
    for (int d = 0; d < dim && n > 0; ++d) out[static_cast<size_t>(s) * dim + d] /= static_cast<double>(n);
  }
  return out;
}

std::vector<double> GemPoolNaive(const std::vector<float>& features, int dim, const RegionSet& regions,
                                 const GemOptions& options) {
  const int S = regions.rows(), N = regions.cols();
  const bool clamp = options.negatives == GemNegatives::kClamp;
  std::vector<double> out(static_cast<size_t>(S) * dim, 0.0);
  for (int s = 0; s < S; ++s)
    for (int d = 0; d < dim; ++d) {
      double sum = 0;
      int64_t n = 0;
      for (int p = 0; p < N; ++p) {
        if (!regions.Get(s, p)) continue;
        const double x = features[static_cast<size_t>(p) * dim + d];
        sum += SignedPow(clamp ? std::max(x, 1e-6) : x, options.p);
        ++n;
      }
      out[static_cast<size_t>(s) * dim + d] = n > 0 ? SignedPow(sum / static_cast<double>(n), 1.0 / options.p) : 0.0;
    }
  return out;
}

}  // namespace vpr
