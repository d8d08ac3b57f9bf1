#include "aggregate/vlad.h"

#include <cblas.h>

#include <cmath>

#include "util/error.h"

namespace vpr {

void HardVlad(const AssignedFeatures& a, const RegionSet& regions, double* out) {
  const int S = regions.rows(), N = a.num_patches, D = a.dim, C = a.num_clusters;
  VPR_CHECK(regions.cols() == N, "regions have {} columns but the feature grid has {} patches", regions.cols(), N);
  const int64_t row_len = static_cast<int64_t>(C) * D;
  std::fill(out, out + S * row_len, 0.0);
  if (S == 0) return;
  // Patches of each cluster (ascending patch index).
  std::vector<std::vector<int>> members(C);
  for (int p = 0; p < N; ++p) members[a.labels[p]].push_back(p);
  std::vector<double> B, R;
  for (int k = 0; k < C; ++k) {
    const auto& P = members[k];
    const int nk = static_cast<int>(P.size());
    if (nk == 0) continue;
    B.assign(static_cast<size_t>(S) * nk, 0.0);
    for (int s = 0; s < S; ++s)
      for (int j = 0; j < nk; ++j)
        if (regions.Get(s, P[j])) B[static_cast<size_t>(s) * nk + j] = 1.0;
    R.resize(static_cast<size_t>(nk) * D);
    for (int j = 0; j < nk; ++j) {
      const float* r = a.residuals.data() + static_cast<size_t>(P[j]) * D;
      double* dst = R.data() + static_cast<size_t>(j) * D;
      for (int d = 0; d < D; ++d) dst[d] = r[d];
    }
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, S, D, nk, 1.0, B.data(), nk, R.data(), D, 0.0,
                out + static_cast<int64_t>(k) * D, static_cast<int>(row_len));
  }
  // Intra-normalisation of every [s, k] block, then the whole row (F.normalize, eps 1e-12).
  NormalizeRowsD(out, static_cast<int64_t>(S) * C, D);
  NormalizeRowsD(out, S, row_len);
}

std::vector<double> HardVlad(const AssignedFeatures& a, const RegionSet& regions) {
  std::vector<double> out(static_cast<size_t>(regions.rows()) * a.num_clusters * a.dim);
  HardVlad(a, regions, out.data());
  return out;
}

std::vector<double> HardVladNaive(const AssignedFeatures& a, const RegionSet& regions) {
  const int S = regions.rows(), N = a.num_patches, D = a.dim, C = a.num_clusters;
  std::vector<double> out(static_cast<size_t>(S) * C * D, 0.0);
  for (int s = 0; s < S; ++s) {
    double* row = out.data() + static_cast<size_t>(s) * C * D;
    for (int p = 0; p < N; ++p) {
      if (!regions.Get(s, p)) continue;
      double* blk = row + static_cast<size_t>(a.labels[p]) * D;
      const float* r = a.residuals.data() + static_cast<size_t>(p) * D;
      for (int d = 0; d < D; ++d) blk[d] += r[d];
    }
    for (int k = 0; k < C; ++k) {
      double n = 0;
      for (int d = 0; d < D; ++d) n += row[k * D + d] * row[k * D + d];
      n = std::max(std::sqrt(n), 1e-12);
      for (int d = 0; d < D; ++d) row[k * D + d] /= n;
    }
    double n = 0;
    for (int i = 0; i < C * D; ++i) n += row[i] * row[i];
    n = std::max(std::sqrt(n), 1e-12);
    for (int i = 0; i < C * D; ++i) row[i] /= n;
  }
  return out;
}

std::vector<double> GlobalVlad(const AssignedFeatures& a) {
  RegionSet all(1, a.num_patches);
  for (int p = 0; p < a.num_patches; ++p) all.Set(0, p);
  return HardVlad(a, all);
}

}  // namespace vpr
