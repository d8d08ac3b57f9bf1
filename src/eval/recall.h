// Recall@K (SPEC section 2 step 10): a query is a hit at K if any of its top-K images is a positive.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vpr {

struct RecallOptions {
  std::vector<int> ks = {1, 5, 10};
  // "skip" (the SegVLAD code's calc_recall): queries without positives are left out of the denominator;
  // "all" (the VG benchmark convention): they count as misses.
  std::string queries_without_positives = "skip";
  void Check() const;
};

struct RecallResult {
  std::vector<int> ks;
  std::vector<double> recall;       // fractions in [0, 1], one per k
  int64_t num_queries = 0, denominator = 0, queries_without_positives = 0;
  std::vector<int> first_hit;       // per query: 0-based rank of the first positive, -1 none, -2 no positives
};

RecallResult ComputeRecall(const std::vector<std::vector<int64_t>>& predictions,
                           const std::vector<std::vector<int64_t>>& positives, const RecallOptions& options);

}  // namespace vpr
