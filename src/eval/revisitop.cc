#include "eval/revisitop.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "util/error.h"

namespace vpr::revisitop {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void CheckSizes(const std::vector<std::vector<int64_t>>& rankings, const std::vector<std::vector<int64_t>>& ok,
                const std::vector<std::vector<int64_t>>& junk, const char* what) {
  if (ok.size() != rankings.size() || junk.size() != rankings.size())
    ThrowConfig("{}: {} rankings but {} ok sets and {} junk sets (one of each per query expected)", what,
                rankings.size(), ok.size(), junk.size());
}

// Ranks (0-based positions) of the ranking's ok images after removing junk, as revisitop computes them:
// positions found with np.in1d, each positive shifted down by the number of junk positions before it.
std::vector<int64_t> PositiveRanks(const std::vector<int64_t>& ranking, const std::vector<int64_t>& ok,
                                   const std::vector<int64_t>& junk) {
  const std::unordered_set<int64_t> ok_set(ok.begin(), ok.end()), junk_set(junk.begin(), junk.end());
  std::vector<int64_t> pos, junk_pos;
  for (size_t j = 0; j < ranking.size(); ++j) {
    if (ok_set.count(ranking[j])) pos.push_back(static_cast<int64_t>(j));
    if (junk_set.count(ranking[j])) junk_pos.push_back(static_cast<int64_t>(j));
  }
  // Strictly-before comparison: an image that is both ok and junk is not shifted by itself.
  size_t ij = 0;
  int64_t k = 0;
  for (auto& p : pos) {
    while (ij < junk_pos.size() && p > junk_pos[ij]) {
      ++k;
      ++ij;
    }
    p -= k;
  }
  return pos;
}

}  // namespace

Protocol ParseProtocol(std::string_view name) {
  if (name == "easy") return Protocol::kEasy;
  if (name == "medium") return Protocol::kMedium;
  if (name == "hard") return Protocol::kHard;
  ThrowConfig("revisitop protocol '{}' is unknown (expected easy, medium or hard)", name);
}

std::string ProtocolName(Protocol p) {
  switch (p) {
    case Protocol::kEasy: return "easy";
    case Protocol::kMedium: return "medium";
    case Protocol::kHard: return "hard";
  }
  return "?";
}

ProtocolSets MakeProtocol(const QueryLabels& l, Protocol protocol) {
  ProtocolSets s;
  auto append = [](std::vector<int64_t>& dst, const std::vector<int64_t>& src) {
    dst.insert(dst.end(), src.begin(), src.end());
  };
  switch (protocol) {
    case Protocol::kEasy:
      s.ok = l.easy;
      append(s.junk, l.junk);
      append(s.junk, l.hard);
      break;
    case Protocol::kMedium:
      append(s.ok, l.easy);
      append(s.ok, l.hard);
      s.junk = l.junk;
      break;
    case Protocol::kHard:
      s.ok = l.hard;
      append(s.junk, l.junk);
      append(s.junk, l.easy);
      break;
  }
  return s;
}

double ComputeAp(const std::vector<int64_t>& pos, int64_t nres) {
  VPR_CHECK(nres > 0, "ComputeAp needs at least one positive, got nres = {}", nres);
  const double recall_step = 1.0 / static_cast<double>(nres);
  double ap = 0.0;
  for (size_t j = 0; j < pos.size(); ++j) {
    const double rank = static_cast<double>(pos[j]);
    const double precision_0 = pos[j] == 0 ? 1.0 : static_cast<double>(j) / rank;
    const double precision_1 = static_cast<double>(j + 1) / (rank + 1.0);
    ap += (precision_0 + precision_1) * recall_step / 2.0;
  }
  return ap;
}

MapResult ComputeMap(const std::vector<std::vector<int64_t>>& rankings, const std::vector<std::vector<int64_t>>& ok,
                     const std::vector<std::vector<int64_t>>& junk, const std::vector<int>& kappas) {
  CheckSizes(rankings, ok, junk, "revisitop ComputeMap");
  for (int k : kappas)
    if (k <= 0) ThrowConfig("revisitop mP@k: k must be positive, got {}", k);
  const size_t nq = rankings.size();
  MapResult r;
  r.kappas = kappas;
  r.ap.assign(nq, kNaN);
  r.prs.assign(nq, std::vector<double>(kappas.size(), kNaN));
  r.mp.assign(kappas.size(), 0.0);
  double sum_ap = 0.0;
  for (size_t q = 0; q < nq; ++q) {
    if (ok[q].empty()) continue;
    ++r.num_evaluated;
    std::vector<int64_t> pos = PositiveRanks(rankings[q], ok[q], junk[q]);
    const double ap = ComputeAp(pos, static_cast<int64_t>(ok[q].size()));
    r.ap[q] = ap;
    sum_ap += ap;
    const int64_t last = pos.empty() ? 0 : pos.back() + 1;  // 1-based rank of the last retrieved positive
    for (size_t j = 0; j < kappas.size(); ++j) {
      double p = 0.0;
      if (!pos.empty()) {
        const int64_t kq = std::min<int64_t>(last, kappas[j]);
        int64_t hits = 0;
        for (int64_t v : pos) hits += (v + 1 <= kq);
        p = static_cast<double>(hits) / static_cast<double>(kq);
      }
      r.prs[q][j] = p;
      r.mp[j] += p;
    }
  }
  if (r.num_evaluated > 0) {
    r.map = sum_ap / static_cast<double>(r.num_evaluated);
    for (auto& v : r.mp) v /= static_cast<double>(r.num_evaluated);
  } else {
    // revisitop would divide by zero; NaN says "nothing to evaluate" without inventing a number.
    r.map = kNaN;
    for (auto& v : r.mp) v = kNaN;
  }
  return r;
}

std::vector<double> RecallAtKWithoutJunk(const std::vector<std::vector<int64_t>>& rankings,
                                         const std::vector<std::vector<int64_t>>& ok,
                                         const std::vector<std::vector<int64_t>>& junk, const std::vector<int>& ks,
                                         int64_t* num_evaluated) {
  CheckSizes(rankings, ok, junk, "revisitop RecallAtKWithoutJunk");
  for (int k : ks)
    if (k <= 0) ThrowConfig("revisitop R@K: K must be positive, got {}", k);
  std::vector<double> hits(ks.size(), 0.0);
  int64_t evaluated = 0;
  for (size_t q = 0; q < rankings.size(); ++q) {
    if (ok[q].empty()) continue;
    ++evaluated;
    const std::unordered_set<int64_t> ok_set(ok[q].begin(), ok[q].end()), junk_set(junk[q].begin(), junk[q].end());
    // Rank (0-based, junk removed) of the first ok image; an image that is both ok and junk counts as ok,
    // matching compute_map, which never shifts a positive by itself.
    int64_t first = -1, kept = 0;
    for (int64_t id : rankings[q]) {
      if (ok_set.count(id)) {
        first = kept;
        break;
      }
      if (!junk_set.count(id)) ++kept;
    }
    if (first < 0) continue;
    for (size_t j = 0; j < ks.size(); ++j)
      if (first < ks[j]) hits[j] += 1.0;
  }
  if (num_evaluated) *num_evaluated = evaluated;
  for (auto& h : hits) h = evaluated > 0 ? h / static_cast<double>(evaluated) : kNaN;
  return hits;
}

ProtocolResult Evaluate(const std::vector<std::vector<int64_t>>& rankings, const std::vector<QueryLabels>& labels,
                        Protocol protocol, const std::vector<int>& kappas, const std::vector<int>& ks) {
  if (labels.size() != rankings.size())
    ThrowConfig("revisitop Evaluate: {} rankings but {} labelled queries", rankings.size(), labels.size());
  std::vector<std::vector<int64_t>> ok(labels.size()), junk(labels.size());
  for (size_t q = 0; q < labels.size(); ++q) {
    ProtocolSets s = MakeProtocol(labels[q], protocol);
    ok[q] = std::move(s.ok);
    junk[q] = std::move(s.junk);
  }
  ProtocolResult r;
  r.protocol = protocol;
  r.map = ComputeMap(rankings, ok, junk, kappas);
  r.ks = ks;
  r.recall = RecallAtKWithoutJunk(rankings, ok, junk, ks);
  return r;
}

}  // namespace vpr::revisitop
