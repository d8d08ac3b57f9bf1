#include "aggregate/soft_vlad.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace vpr {
namespace {

constexpr int kRegionChunk = 32;  // regions per GEMM: bounds the stacked (chunk*C x N) weight matrix

void Normalize(double* out, int S, int C, int D) {
  NormalizeRowsD(out, static_cast<int64_t>(S) * C, D);
  NormalizeRowsD(out, S, static_cast<int64_t>(C) * D);
}

// alpha and the per-cluster subtracted centre b_k of the chosen definition (see the header).
void DefinitionTerms(const Vocabulary& vocab, SoftVladDefinition def, double& alpha, std::vector<double>& b) {
  const int C = vocab.num_clusters, D = vocab.dim;
  b.assign(static_cast<size_t>(C) * D, 0.0);
  if (def == SoftVladDefinition::kNetVlad) {
    alpha = 1.0;
    for (size_t i = 0; i < b.size(); ++i) b[i] = vocab.centers[i];
    return;
  }
  alpha = C;
  std::vector<double> sum(D, 0.0);
  for (int c = 0; c < C; ++c)
    for (int d = 0; d < D; ++d) sum[d] += vocab.centers[static_cast<size_t>(c) * D + d];
  for (int k = 0; k < C; ++k) std::copy(sum.begin(), sum.end(), b.begin() + static_cast<size_t>(k) * D);
}

}  // namespace

void SoftVladOptions::Check() const {
  if (!std::isfinite(temperature) || temperature <= 0)
    ThrowConfig("aggregation_options.temperature = {} for vlad-soft: expected a finite number > 0", temperature);
}

SoftVladDefinition ParseSoftVladDefinition(const std::string& name) {
  if (name == "anyloc") return SoftVladDefinition::kAnyLoc;
  if (name == "netvlad") return SoftVladDefinition::kNetVlad;
  ThrowConfig("aggregation_options.soft_definition = '{}': expected anyloc or netvlad", name);
}

std::string SoftVladDefinitionName(SoftVladDefinition d) {
  return d == SoftVladDefinition::kAnyLoc ? "anyloc" : "netvlad";
}

std::vector<double> SoftAssignment(const float* x, int N, const Vocabulary& vocab, double temperature) {
  const int C = vocab.num_clusters, D = vocab.dim;
  // Cosines in float64 (the reference's are float32: the difference is far below the parity tolerance).
  const std::vector<double> X(x, x + static_cast<size_t>(N) * D);
  const std::vector<double> Cn(vocab.normalized.begin(), vocab.normalized.end());
  std::vector<double> w(static_cast<size_t>(N) * C);
  if (N > 0)
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, N, C, D, 1.0, X.data(), D, Cn.data(), D, 0.0, w.data(), C);
  for (int q = 0; q < N; ++q) {
    double* row = w.data() + static_cast<size_t>(q) * C;
    const double mx = temperature * *std::max_element(row, row + C);
    double z = 0;
    for (int k = 0; k < C; ++k) z += row[k] = std::exp(temperature * row[k] - mx);
    for (int k = 0; k < C; ++k) row[k] /= z;
  }
  return w;
}

void SoftVlad(const float* x, int N, const Vocabulary& vocab, const RegionSet& regions,
              const SoftVladOptions& options, double* out) {
  options.Check();
  VPR_CHECK(regions.cols() == N, "SoftVlad: regions have {} columns but the feature grid has {} patches",
            regions.cols(), N);
  const int S = regions.rows(), C = vocab.num_clusters, D = vocab.dim;
  const int64_t row_len = static_cast<int64_t>(C) * D;
  std::fill(out, out + S * row_len, 0.0);
  if (S == 0 || N == 0) return;
  const std::vector<double> W = SoftAssignment(x, N, vocab, options.temperature);
  double alpha = 1;
  std::vector<double> b;
  DefinitionTerms(vocab, options.definition, alpha, b);
  const std::vector<double> X(x, x + static_cast<size_t>(N) * D);
  // Stacked weights: row (s, k) = m_s .* w_k, so the product lands in out's cluster-major layout directly.
  std::vector<double> B;
  std::vector<double> mass(static_cast<size_t>(kRegionChunk) * C);  // (M W)[s, k] = sum_{q in s} w_qk
  for (int s0 = 0; s0 < S; s0 += kRegionChunk) {
    const int ns = std::min(kRegionChunk, S - s0);
    B.assign(static_cast<size_t>(ns) * C * N, 0.0);
    std::fill(mass.begin(), mass.end(), 0.0);
    for (int i = 0; i < ns; ++i)
      for (int q = 0; q < N; ++q) {
        if (!regions.Get(s0 + i, q)) continue;
        const double* wq = W.data() + static_cast<size_t>(q) * C;
        for (int k = 0; k < C; ++k) {
          B[(static_cast<size_t>(i) * C + k) * N + q] = wq[k];
          mass[static_cast<size_t>(i) * C + k] += wq[k];
        }
      }
    double* dst = out + s0 * row_len;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, ns * C, D, N, alpha, B.data(), N, X.data(), D, 0.0, dst,
                D);
    for (int i = 0; i < ns; ++i)
      for (int k = 0; k < C; ++k) {
        const double m = mass[static_cast<size_t>(i) * C + k];
        double* blk = dst + i * row_len + static_cast<int64_t>(k) * D;
        const double* bk = b.data() + static_cast<size_t>(k) * D;
        for (int d = 0; d < D; ++d) blk[d] -= m * bk[d];
      }
  }
  Normalize(out, S, C, D);
}

std::vector<double> SoftVlad(const std::vector<float>& x, const Vocabulary& vocab, const RegionSet& regions,
                             const SoftVladOptions& options) {
  std::vector<double> out(static_cast<size_t>(regions.rows()) * vocab.num_clusters * vocab.dim);
  SoftVlad(x.data(), static_cast<int>(x.size() / vocab.dim), vocab, regions, options, out.data());
  return out;
}

std::vector<double> SoftVladNaive(const std::vector<float>& x, const Vocabulary& vocab, const RegionSet& regions,
                                  const SoftVladOptions& options) {
  const int S = regions.rows(), N = regions.cols(), C = vocab.num_clusters, D = vocab.dim;
  std::vector<double> out(static_cast<size_t>(S) * C * D, 0.0);
  for (int s = 0; s < S; ++s)
    for (int q = 0; q < N; ++q) {
      if (!regions.Get(s, q)) continue;
      const float* xq = x.data() + static_cast<size_t>(q) * D;
      // Cosine to each normalised centre, softmax with the temperature.
      std::vector<double> w(C);
      double z = 0;
      for (int k = 0; k < C; ++k) {
        double dot = 0;
        for (int d = 0; d < D; ++d) dot += static_cast<double>(xq[d]) * vocab.normalized[static_cast<size_t>(k) * D + d];
        z += w[k] = std::exp(options.temperature * dot);
      }
      for (int k = 0; k < C; ++k) {
        double* blk = out.data() + (static_cast<size_t>(s) * C + k) * D;
        for (int d = 0; d < D; ++d) {
          double r = 0;
          if (options.definition == SoftVladDefinition::kNetVlad) {
            r = static_cast<double>(xq[d]) - vocab.centers[static_cast<size_t>(k) * D + d];
          } else {
            for (int c = 0; c < C; ++c) r += static_cast<double>(xq[d]) - vocab.centers[static_cast<size_t>(c) * D + d];
          }
          blk[d] += w[k] / z * r;
        }
      }
    }
  Normalize(out.data(), S, C, D);
  return out;
}

}  // namespace vpr
