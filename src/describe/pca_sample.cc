#include "describe/pca_sample.h"

#include <random>
#include <utility>

#include "aggregate/pca.h"

namespace vpr {

std::vector<int> PcaSampleRows(int num_segments, double ratio, uint64_t seed, uint64_t image) {
  const int S = num_segments;
  const auto take = static_cast<int64_t>(static_cast<double>(S) * ratio);
  std::vector<int> rows(S);
  for (int s = 0; s < S; ++s) rows[s] = s;
  if (ratio < 1.0) {
    std::mt19937_64 rng(DeriveSeed(seed, image));
    for (int s = S - 1; s > 0; --s) std::swap(rows[s], rows[rng() % static_cast<uint64_t>(s + 1)]);
  }
  rows.resize(static_cast<size_t>(take));
  return rows;
}

}  // namespace vpr
