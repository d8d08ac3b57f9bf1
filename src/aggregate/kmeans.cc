#include "aggregate/kmeans.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/error.h"
#include "util/splitmix.h"
#include "util/thread_pool.h"

namespace vpr {

namespace {
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr size_t kBlock = 512;  // fixed row blocks: the product's rounding never depends on the thread count
}  // namespace

std::vector<int> CosineAssign(const float* x, size_t n, int dim, const float* centres, int k, int threads,
                              std::vector<float>* margin, std::vector<float>* best_cos) {
  VPR_CHECK(k >= 1 && dim >= 1, "CosineAssign: k = {}, dim = {}", k, dim);
  RowMat cn = Eigen::Map<const RowMat>(centres, k, dim);
  for (int c = 0; c < k; ++c) {
    const float nrm = cn.row(c).norm();
    cn.row(c) /= std::max(nrm, 1e-12f);
  }
  std::vector<int> labels(n);
  if (margin) margin->assign(n, 0.f);
  if (best_cos) best_cos->assign(n, 0.f);
  const size_t blocks = (n + kBlock - 1) / kBlock;
  ParallelFor(blocks, threads, [&](size_t bi, int) {
    const size_t r0 = bi * kBlock, rows = std::min(kBlock, n - r0);
    const Eigen::Map<const RowMat> xb(x + r0 * dim, static_cast<Eigen::Index>(rows), dim);
    const RowMat sims = xb * cn.transpose();
    for (size_t r = 0; r < rows; ++r) {
      int best = 0;
      float b1 = -std::numeric_limits<float>::infinity(), b2 = b1;
      for (int c = 0; c < k; ++c) {
        const float s = sims(static_cast<Eigen::Index>(r), c);
        if (s > b1) {
          b2 = b1;
          b1 = s;
          best = c;
        } else if (s > b2) {
          b2 = s;
        }
      }
      labels[r0 + r] = best;
      if (margin) (*margin)[r0 + r] = k > 1 ? b1 - b2 : 1.f;
      if (best_cos) (*best_cos)[r0 + r] = b1;
    }
  });
  return labels;
}

KMeansResult CosineKMeansFromRows(const float* x, size_t n, int dim, const std::vector<uint64_t>& init_rows,
                                  int iterations, int threads) {
  const int k = static_cast<int>(init_rows.size());
  VPR_CHECK(k >= 1 && n >= static_cast<size_t>(k), "cosine k-means needs at least k = {} rows, got {}", k, n);
  KMeansResult res;
  res.centres.resize(static_cast<size_t>(k) * dim);
  for (int c = 0; c < k; ++c) {
    VPR_CHECK(init_rows[c] < n, "cosine k-means: initial row {} of {} rows", init_rows[c], n);
    std::copy_n(x + init_rows[c] * dim, dim, res.centres.begin() + static_cast<size_t>(c) * dim);
  }
  std::vector<double> sums(static_cast<size_t>(k) * dim);
  std::vector<float> best;
  for (int it = 0; it < iterations; ++it) {
    const std::vector<int> labels = CosineAssign(x, n, dim, res.centres.data(), k, threads, nullptr, &best);
    std::fill(sums.begin(), sums.end(), 0.0);
    res.sizes.assign(k, 0);
    for (size_t i = 0; i < n; ++i) {  // row order: deterministic double sums
      double* s = sums.data() + static_cast<size_t>(labels[i]) * dim;
      const float* xi = x + i * dim;
      for (int d = 0; d < dim; ++d) s[d] += xi[d];
      ++res.sizes[labels[i]];
    }
    // Rows by how badly they are represented (lowest best cosine first, then row order): seeds for empty
    // clusters.
    std::vector<size_t> worst;
    for (int c = 0; c < k; ++c) {
      if (res.sizes[c] > 0) {
        const double inv = 1.0 / static_cast<double>(res.sizes[c]);
        for (int d = 0; d < dim; ++d)
          res.centres[static_cast<size_t>(c) * dim + d] = static_cast<float>(sums[static_cast<size_t>(c) * dim + d] * inv);
        continue;
      }
      if (worst.empty()) {
        worst.resize(n);
        for (size_t i = 0; i < n; ++i) worst[i] = i;
        std::stable_sort(worst.begin(), worst.end(), [&](size_t a, size_t b) { return best[a] < best[b]; });
        std::reverse(worst.begin(), worst.end());  // pop_back takes the worst
      }
      std::copy_n(x + worst.back() * dim, dim, res.centres.begin() + static_cast<size_t>(c) * dim);
      worst.pop_back();
    }
    res.iterations = it + 1;
  }
  // Sizes that match the returned centres.
  const std::vector<int> labels = CosineAssign(x, n, dim, res.centres.data(), k, threads);
  res.sizes.assign(k, 0);
  for (int l : labels) ++res.sizes[l];
  return res;
}

KMeansResult CosineKMeans(const float* x, size_t n, int dim, int k, int iterations, uint64_t seed, int threads) {
  VPR_CHECK(k >= 1 && n >= static_cast<size_t>(k), "cosine k-means needs at least k = {} rows, got {}", k, n);
  SplitMix rng(seed, "kmeans-init");
  const std::vector<int64_t> rows = rng.Sample(static_cast<int64_t>(n), k);
  return CosineKMeansFromRows(x, n, dim, std::vector<uint64_t>(rows.begin(), rows.end()), iterations, threads);
}

}  // namespace vpr
