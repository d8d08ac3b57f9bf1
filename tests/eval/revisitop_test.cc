#include "eval/revisitop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>

#include "io/npy.h"
#include "io/pickle.h"
#include "test_support.h"
#include "util/fs.h"

namespace vpr::revisitop {
namespace {

// Worked by hand (see the comments): query 0 has ok {1, 4} and junk {2}, query 1 ok {0}, query 2 no ok.
TEST(Revisitop, HandWorkedMapAndPrecision) {
  const std::vector<int64_t> ranking = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const std::vector<std::vector<int64_t>> rankings = {ranking, ranking, ranking};
  const std::vector<std::vector<int64_t>> ok = {{1, 4}, {0}, {}};
  const std::vector<std::vector<int64_t>> junk = {{2}, {}, {3}};
  const MapResult r = ComputeMap(rankings, ok, junk, {1, 5, 10});
  // Query 0: positives at ranks 1 and 4; junk at rank 2 shifts the second one to 3.
  //   AP = 1/2 * [(0/1 + 1/2)/2 + (1/3 + 2/4)/2] = 1/8 + 5/24 = 1/3.
  //   1-based ranks {2, 4}; last = 4: P@1 = 0/1, P@5 = P@10 = 2/4 (k clipped to 4).
  // Query 1: the positive is first: AP = (1 + 1)/2 = 1, P@k = 1/1 for every k.
  EXPECT_NEAR(r.ap[0], 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.ap[1], 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.ap[2]));
  EXPECT_EQ(r.num_evaluated, 2);
  EXPECT_NEAR(r.map, (1.0 / 3.0 + 1.0) / 2.0, 1e-12);
  EXPECT_NEAR(r.prs[0][0], 0.0, 1e-12);
  EXPECT_NEAR(r.prs[0][1], 0.5, 1e-12);
  EXPECT_NEAR(r.prs[0][2], 0.5, 1e-12);
  EXPECT_NEAR(r.mp[0], 0.5, 1e-12);
  EXPECT_NEAR(r.mp[1], 0.75, 1e-12);
  EXPECT_NEAR(r.mp[2], 0.75, 1e-12);
  EXPECT_TRUE(std::isnan(r.prs[2][0]));

  // R@K without junk: query 0's list becomes 0,1,3,4,...: first ok at 0-based rank 1.
  int64_t evaluated = 0;
  const auto rec = RecallAtKWithoutJunk(rankings, ok, junk, {1, 2, 5}, &evaluated);
  EXPECT_EQ(evaluated, 2);
  EXPECT_NEAR(rec[0], 0.5, 1e-12);
  EXPECT_NEAR(rec[1], 1.0, 1e-12);
  EXPECT_NEAR(rec[2], 1.0, 1e-12);
}

TEST(Revisitop, JunkRemovalChangesRecall) {
  // Junk ranked before the only positive: without removal the positive would be at rank 2 (a miss at K=2);
  // removing the two junk images moves it to rank 0.
  const std::vector<std::vector<int64_t>> rankings = {{7, 8, 3, 1}};
  const auto rec = RecallAtKWithoutJunk(rankings, {{3}}, {{7, 8}}, {1});
  EXPECT_NEAR(rec[0], 1.0, 1e-12);
  const auto rec_nojunk = RecallAtKWithoutJunk(rankings, {{3}}, {{}}, {1, 3});
  EXPECT_NEAR(rec_nojunk[0], 0.0, 1e-12);
  EXPECT_NEAR(rec_nojunk[1], 1.0, 1e-12);
}

TEST(Revisitop, ProtocolsFromLabels) {
  const QueryLabels l{{1}, {4}, {2}};
  const ProtocolSets med = MakeProtocol(l, Protocol::kMedium);
  EXPECT_EQ(med.ok, (std::vector<int64_t>{1, 4}));
  EXPECT_EQ(med.junk, (std::vector<int64_t>{2}));
  const ProtocolSets hard = MakeProtocol(l, Protocol::kHard);
  EXPECT_EQ(hard.ok, (std::vector<int64_t>{4}));
  EXPECT_EQ(hard.junk, (std::vector<int64_t>{2, 1}));
  const ProtocolSets easy = MakeProtocol(l, Protocol::kEasy);
  EXPECT_EQ(easy.ok, (std::vector<int64_t>{1}));
  EXPECT_EQ(easy.junk, (std::vector<int64_t>{2, 4}));

  const std::vector<std::vector<int64_t>> rankings = {{0, 1, 2, 3, 4}};
  // Hard: positive 4 at rank 4, junk 1 and 2 before it -> rank 2: AP = (0/2 + 1/3)/2 = 1/6.
  EXPECT_NEAR(Evaluate(rankings, {l}, Protocol::kHard).map.map, 1.0 / 6.0, 1e-12);
  // Easy: positive 1 at rank 1, no junk before it: AP = (0/1 + 1/2)/2 = 1/4.
  EXPECT_NEAR(Evaluate(rankings, {l}, Protocol::kEasy).map.map, 0.25, 1e-12);
  EXPECT_EQ(ParseProtocol("medium"), Protocol::kMedium);
  EXPECT_THROW_WITH(ParseProtocol("Medium"), "Medium", "easy, medium or hard");
}

TEST(Revisitop, TruncatedRankingWithoutPositives) {
  // The positive is not in the (truncated) list: AP and precisions are 0, and the query still counts.
  const MapResult r = ComputeMap({{0, 1}, {5}}, {{5}, {5}}, {{}, {}}, {1});
  EXPECT_EQ(r.num_evaluated, 2);
  EXPECT_NEAR(r.ap[0], 0.0, 1e-12);
  EXPECT_NEAR(r.prs[0][0], 0.0, 1e-12);
  EXPECT_NEAR(r.ap[1], 1.0, 1e-12);
  EXPECT_NEAR(r.map, 0.5, 1e-12);
}

TEST(Revisitop, RejectsBadInput) {
  EXPECT_THROW_WITH(ComputeMap({{0}}, {}, {}, {1}), "1 rankings", "0 ok sets");
  EXPECT_THROW_WITH(ComputeMap({{0}}, {{0}}, {{}}, {0}), "k must be positive");
}

std::vector<int64_t> IndexArray(const py::ValuePtr& v, const std::string& what) {
  if (v->kind == py::Kind::kNdArray) return v->array.ToInt64s(what);
  std::vector<int64_t> out;
  for (const auto& x : v->AsSeq(what)) out.push_back(x->AsInt(what));
  return out;
}

// ../shared/fixtures/revisitop/dev: expected.json was computed by revisitop's own compute_map.
TEST(Revisitop, ReproducesRevisitopFixture) {
  const fs::path dir = test::SharedDir() / "fixtures" / "revisitop" / "dev";
  if (!fs::exists(dir / "expected.json")) GTEST_SKIP() << "fixture folder " << dir << " is absent";
  const py::ValuePtr root = py::LoadPickle(dir / "gnd_synth.pkl");
  const auto& gnd = root->Get("gnd", "gnd_synth.pkl")->AsSeq("gnd_synth.pkl: gnd");
  std::vector<QueryLabels> labels;
  for (size_t q = 0; q < gnd.size(); ++q) {
    const std::string w = "gnd_synth.pkl: gnd[" + std::to_string(q) + "]";
    labels.push_back({IndexArray(gnd[q]->Get("easy", w), w + ".easy"), IndexArray(gnd[q]->Get("hard", w), w + ".hard"),
                      IndexArray(gnd[q]->Get("junk", w), w + ".junk")});
  }
  const py::NdArray sim = LoadNpy(dir / "sim_db_by_query.npy");
  ASSERT_EQ(sim.shape.size(), 2u);
  const int64_t ndb = sim.shape[0], nq = sim.shape[1];
  ASSERT_EQ(static_cast<size_t>(nq), labels.size());
  const std::vector<double> s = sim.ToDoubles("sim_db_by_query.npy");
  std::vector<std::vector<int64_t>> rankings(nq);
  for (int64_t q = 0; q < nq; ++q) {
    auto& r = rankings[q];
    r.resize(ndb);
    std::iota(r.begin(), r.end(), 0);
    // argsort(-sim, axis=0); the fixture has no ties.
    std::stable_sort(r.begin(), r.end(), [&](int64_t a, int64_t b) { return s[a * nq + q] > s[b * nq + q]; });
  }
  const nlohmann::json expected = nlohmann::json::parse(ReadFile(dir / "expected.json"));
  for (const char* name : {"easy", "medium", "hard"}) {
    SCOPED_TRACE(name);
    const auto& e = expected.at("protocols").at(name);
    const ProtocolResult r = Evaluate(rankings, labels, ParseProtocol(name), {1, 5, 10});
    EXPECT_NEAR(r.map.map, e.at("mAP").get<double>(), 1e-6);
    EXPECT_NEAR(r.map.mp[0], e.at("mP@k").at("1").get<double>(), 1e-6);
    EXPECT_NEAR(r.map.mp[1], e.at("mP@k").at("5").get<double>(), 1e-6);
    EXPECT_NEAR(r.map.mp[2], e.at("mP@k").at("10").get<double>(), 1e-6);
    const auto& aps = e.at("AP_per_query");
    ASSERT_EQ(aps.size(), static_cast<size_t>(nq));
    for (int64_t q = 0; q < nq; ++q) {
      if (aps[q].is_null())
        EXPECT_TRUE(std::isnan(r.map.ap[q])) << "query " << q;
      else
        EXPECT_NEAR(r.map.ap[q], aps[q].get<double>(), 1e-6) << "query " << q;
    }
  }
}

}  // namespace
}  // namespace vpr::revisitop
