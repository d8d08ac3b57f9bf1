#include "eval/recall.h"

#include <algorithm>

#include "util/error.h"

namespace vpr {

void RecallOptions::Check() const {
  if (ks.empty()) ThrowConfig("eval.recall_at: at least one K is needed");
  for (int k : ks)
    if (k < 1) ThrowConfig("eval.recall_at: K = {} must be >= 1", k);
  if (queries_without_positives != "skip" && queries_without_positives != "all")
    ThrowConfig("eval.queries_without_positives: '{}' is not one of skip, all", queries_without_positives);
}

RecallResult ComputeRecall(const std::vector<std::vector<int64_t>>& predictions,
                           const std::vector<std::vector<int64_t>>& positives, const RecallOptions& o) {
  o.Check();
  if (predictions.size() != positives.size())
    Throw("{} queries have predictions but the ground truth has {} queries", predictions.size(), positives.size());
  RecallResult r;
  r.ks = o.ks;
  r.num_queries = static_cast<int64_t>(predictions.size());
  r.first_hit.assign(predictions.size(), -1);
  std::vector<int64_t> hits(o.ks.size(), 0);
  for (size_t q = 0; q < predictions.size(); ++q) {
    const auto& pos = positives[q];
    if (pos.empty()) {
      r.first_hit[q] = -2;
      ++r.queries_without_positives;
      continue;
    }
    for (size_t j = 0; j < predictions[q].size(); ++j)
      if (std::find(pos.begin(), pos.end(), predictions[q][j]) != pos.end()) {
        r.first_hit[q] = static_cast<int>(j);
        break;
      }
    for (size_t i = 0; i < o.ks.size(); ++i)
      if (r.first_hit[q] >= 0 && r.first_hit[q] < o.ks[i]) ++hits[i];
  }
  r.denominator = o.queries_without_positives == "skip" ? r.num_queries - r.queries_without_positives : r.num_queries;
  for (size_t i = 0; i < o.ks.size(); ++i)
    r.recall.push_back(r.denominator > 0 ? static_cast<double>(hits[i]) / static_cast<double>(r.denominator) : 0.0);
  return r;
}

}  // namespace vpr
