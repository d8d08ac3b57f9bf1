// The Revisited Oxford / Paris evaluation (Radenovic et al., CVPR 2018; SPEC section 3): per-query labels
// easy / hard / junk, the Easy, Medium and Hard protocols, mAP and mP@k exactly as revisitop's compute_map
// computes them, and Recall@K with junk removed from the ranking (our definition; the paper gives none).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace vpr::revisitop {

// Easy: ok = easy, junk = junk + hard. Medium: ok = easy + hard, junk = junk. Hard: ok = hard,
// junk = junk + easy (revisitop's example_evaluate.py).
enum class Protocol { kEasy, kMedium, kHard };
Protocol ParseProtocol(std::string_view name);  // "easy" | "medium" | "hard" (throws ConfigError)
std::string ProtocolName(Protocol p);

// One query's labels as in gnd_*.pkl (0-based database indices).
struct QueryLabels {
  std::vector<int64_t> easy, hard, junk;
};

// The ok and junk sets of one query under a protocol, in the concatenation order revisitop uses
// (e.g. Medium ok = easy then hard); duplicates are kept because they count in the AP's denominator.
struct ProtocolSets {
  std::vector<int64_t> ok, junk;
};
ProtocolSets MakeProtocol(const QueryLabels& labels, Protocol protocol);

// revisitop's compute_ap: `pos` are the 0-based ranks of the retrieved positives after junk removal, in
// increasing order; `nres` the number of positives. Trapezoidal interpolation of the precision-recall curve
// with precision 1 at rank 0.
double ComputeAp(const std::vector<int64_t>& pos, int64_t nres);

struct MapResult {
  double map = 0.0;                      // mean AP over the evaluated queries (fraction, not percent)
  std::vector<double> ap;                // per query; NaN where ok is empty (query skipped)
  std::vector<int> kappas;               // the k of mP@k
  std::vector<double> mp;                // mean precision at each kappa over the evaluated queries
  std::vector<std::vector<double>> prs;  // per query and kappa; NaN where skipped
  int64_t num_evaluated = 0;             // queries with a non-empty ok set
};

// compute_map(ranks, gnd, kappas) of revisitop. rankings[q] lists database indices, best first (revisitop's
// ranks[:, q]). Exactly as revisitop:
//  - queries with an empty ok set are skipped (AP = NaN, excluded from the means);
//  - junk images are removed from the ranking by shifting each positive's rank down by the number of junk
//    images ranked before it;
//  - AP divides by |ok| (so positives missing from a truncated ranking count as never retrieved);
//  - mP@k uses k clipped to the rank of the last retrieved positive: kq = min(max(pos) + 1, k),
//    P = #{pos < kq} / kq.
// One extension: when a query retrieves none of its positives (possible with truncated rankings, where
// revisitop's max() of an empty array would fail) its AP and precisions are 0.
MapResult ComputeMap(const std::vector<std::vector<int64_t>>& rankings,
                     const std::vector<std::vector<int64_t>>& ok,
                     const std::vector<std::vector<int64_t>>& junk, const std::vector<int>& kappas);

// Recall@K with junk removed (our definition, documented in docs/adding-a-dataset.md): junk images are
// deleted from each ranking, and a query is a hit at K when any of the first K remaining images is ok.
// Queries with an empty ok set are skipped, as in compute_map. Returns one fraction per K and the number
// of evaluated queries through `num_evaluated`.
std::vector<double> RecallAtKWithoutJunk(const std::vector<std::vector<int64_t>>& rankings,
                                         const std::vector<std::vector<int64_t>>& ok,
                                         const std::vector<std::vector<int64_t>>& junk,
                                         const std::vector<int>& ks, int64_t* num_evaluated = nullptr);

// All three numbers for one protocol.
struct ProtocolResult {
  Protocol protocol = Protocol::kMedium;
  MapResult map;
  std::vector<int> ks;
  std::vector<double> recall;  // RecallAtKWithoutJunk at ks
};
ProtocolResult Evaluate(const std::vector<std::vector<int64_t>>& rankings, const std::vector<QueryLabels>& labels,
                        Protocol protocol, const std::vector<int>& kappas = {1, 5, 10},
                        const std::vector<int>& ks = {1, 5, 10});

}  // namespace vpr::revisitop
