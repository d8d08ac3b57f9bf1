// Segment retrieval results -> image rankings (paper section 3.4, eq. 5; section 5.3.2; SPEC section 2 step 9).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/enum.h"

namespace vpr {

enum class RankMethod { kSimw, kMaxSeg, kCount, kMaxSim };
template <>
struct EnumNames<RankMethod> {
  static constexpr std::pair<RankMethod, std::string_view> kNames[] = {
      {RankMethod::kSimw, "simw"}, {RankMethod::kMaxSeg, "maxseg"}, {RankMethod::kCount, "count"},
      {RankMethod::kMaxSim, "maxsim"}};
};
enum class SimNormalization { kGlobal, kQuery };
template <>
struct EnumNames<SimNormalization> {
  static constexpr std::pair<SimNormalization, std::string_view> kNames[] = {{SimNormalization::kGlobal, "global"},
                                                                             {SimNormalization::kQuery, "query"}};
};
enum class TieOrder { kNumpy, kIndex };
template <>
struct EnumNames<TieOrder> {
  static constexpr std::pair<TieOrder, std::string_view> kNames[] = {{TieOrder::kNumpy, "numpy"},
                                                                     {TieOrder::kIndex, "index"}};
};

struct RankingOptions {
  // simw   : similarity-weighted frequency (paper eq. 5, the code's max_seg_topk_wt_borda_Im), the default;
  // maxseg : unweighted votes of each query segment's best match (top-1);
  // count  : unweighted votes of all K' matches of every query segment (the code's max_seg_topk);
  // maxsim : images ordered by the best similarity of any of their retrieved segments (paper 5.3.2).
  RankMethod method = RankMethod::kSimw;
  // simw weights w = (sim - min) / (max - min): "global" takes min/max over all query segments x K' matches of
  // the run (the code: rankings depend on the whole query set); "query" over one query image's block.
  SimNormalization normalization = SimNormalization::kGlobal;
  int segments_per_query = 50;  // K': matches of each query segment that vote (the code searches 200, keeps 50)
  int top_k = 10;               // images kept per query
  // Order of equal vote counts for maxseg/count: "numpy" reproduces np.argsort's introsort (numpy 1.24) as
  // the code uses it (for <= 16 candidates: higher image index first); "index": lower image index first.
  TieOrder ties = TieOrder::kNumpy;
  void Check() const;
  bool operator==(const RankingOptions&) const = default;
};

// Per query segment (row-major [num_query_segments, k]): database segment ids (-1 = none) and squared L2
// distances, ordered best first, k >= segments_per_query.
struct SegmentMatches {
  int64_t rows = 0;
  int k = 0;
  std::vector<int64_t> labels;
  std::vector<float> distances;
};

struct Ranking {
  std::vector<std::vector<int64_t>> images;  // per query image: ranked database image indices (<= top_k)
  std::vector<std::vector<double>> scores;   // matching scores (weights, votes or similarity)
  double sims_min = 0, sims_max = 0;         // the global simw normalisation (for the record)
};

// query_offsets: [num_queries + 1] first query segment of each query image; db_image_of: database segment ->
// database image index.
Ranking RankImages(const SegmentMatches& matches, const std::vector<int64_t>& query_offsets,
                   const std::vector<int64_t>& db_image_of, const RankingOptions& options);

// np.argsort(values) (default kind, numpy 1.24 introsort for int64) — exposed for tests.
std::vector<int64_t> NumpyArgsort(const std::vector<int64_t>& values);

}  // namespace vpr
