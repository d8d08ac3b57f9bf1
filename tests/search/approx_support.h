// Test data shared by the approximate-index tests (approx_test.cc, ivf_test.cc): clustered unit rows like
// whitened, L2-normalised segment descriptors, and recall against the exact top-k.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "search/index.h"

namespace vpr::approx_test {

inline constexpr int kDim = 64;

// Unit rows around `places` Gaussian centres (like whitened, L2-normalised segment descriptors).
inline std::vector<float> Clustered(int64_t n, int places, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> centres(static_cast<size_t>(places) * kDim);
  std::mt19937 crng(7);
  for (float& c : centres) c = g(crng);
  std::vector<float> x(static_cast<size_t>(n) * kDim);
  for (int64_t i = 0; i < n; ++i) {
    const float* c = centres.data() + (rng() % places) * kDim;
    double ss = 0;
    for (int j = 0; j < kDim; ++j) {
      x[i * kDim + j] = c[j] + 0.6f * g(rng);
      ss += double{x[i * kDim + j]} * x[i * kDim + j];
    }
    for (int j = 0; j < kDim; ++j) x[i * kDim + j] /= static_cast<float>(std::sqrt(ss));
  }
  return x;
}

inline double Recall(const SearchResult& a, const SearchResult& exact) {
  double hit = 0;
  for (int64_t q = 0; q < exact.nq; ++q) {
    std::vector<int64_t> e(exact.labels.begin() + q * exact.k, exact.labels.begin() + (q + 1) * exact.k);
    std::sort(e.begin(), e.end());
    for (int j = 0; j < a.k; ++j) hit += std::binary_search(e.begin(), e.end(), a.label(q, j));
  }
  return hit / static_cast<double>(exact.nq * exact.k);
}

}  // namespace vpr::approx_test
