// The faiss approximate and compressed indexes (ivf-flat, ivf-pq, hnsw) against exact search on clustered
// synthetic data at stated recalls, the same results at 1 and 2 threads and for the same seed, spec round
// trips and errors, and the PQ storage by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "search/approx_support.h"
#include "search/index.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

using approx_test::kDim;
constexpr int kK = 10;

using approx_test::Clustered;
using approx_test::Recall;

SearchResult BuildAndSearch(const std::string& spec, int threads, const std::vector<float>& db, const std::vector<float>& q) {
  auto idx = MakeIndex(spec, kDim, threads);
  // Two Adds: the first trains the index, the second only adds.
  const int64_t n = static_cast<int64_t>(db.size()) / kDim, half = n / 2;
  idx->Add(db.data(), half);
  idx->Add(db.data() + half * kDim, n - half);
  EXPECT_EQ(idx->size(), n);
  return idx->Search(q.data(), static_cast<int64_t>(q.size()) / kDim, kK);
}

struct Case {
  const char* spec;
  double min_recall;  // recall@10 of the exact top-10 on this data
};

class Approx : public ::testing::TestWithParam<Case> {};

TEST_P(Approx, MeetsItsRecallAndIsReproducible) {
  if (!HaveFaiss()) GTEST_SKIP() << "built without faiss";
  const auto [spec, min_recall] = GetParam();
  const std::vector<float> db = Clustered(6000, 150, 1), q = Clustered(300, 150, 2);
  auto flat = MakeIndex("flat", kDim, 1);
  flat->Add(db.data(), 6000);
  const SearchResult exact = flat->Search(q.data(), 300, kK);
  const SearchResult one = BuildAndSearch(spec, 1, db, q), two = BuildAndSearch(spec, 2, db, q),
                     again = BuildAndSearch(spec, 2, db, q);
  const double recall = Recall(one, exact);
  RecordProperty("recall_at_10", std::to_string(recall));
  EXPECT_GE(recall, min_recall) << spec;
  EXPECT_EQ(one.labels, two.labels) << spec << ": 1 vs 2 threads";
  EXPECT_EQ(one.distances, two.distances) << spec << ": 1 vs 2 threads";
  EXPECT_EQ(two.labels, again.labels) << spec << ": same seed, same index";
  for (int64_t r = 0; r < one.nq; ++r)
    for (int j = 1; j < kK; ++j) EXPECT_LE(one.distance(r, j - 1), one.distance(r, j)) << spec << " row " << r;
}

INSTANTIATE_TEST_SUITE_P(Specs, Approx,
                         // Measured on this data: 1.0 for all but the codes-only PQ (0.665).
                         ::testing::Values(Case{"ivf-flat:64:64", 0.999},  // every list probed: exact
                                           Case{"ivf-flat:64:8", 0.99}, Case{"ivf-pq:64:16:6:8:100", 0.99},
                                           Case{"ivf-pq:64:16:6:8:0", 0.6}, Case{"hnsw:16:40:64", 0.99},
                                           Case{"ivf-flat:64:8:seed=7", 0.99}),
                         [](const auto& info) {
                           std::string s = info.param.spec;
                           for (char& c : s)
                             if (c == ':' || c == '-' || c == '=') c = '_';
                           return s;
                         });

TEST(ApproxSpec, RoundTripsAndErrors) {
  if (!HaveFaiss()) GTEST_SKIP() << "built without faiss";
  for (const char* s : {"ivf-flat:128:4", "ivf-pq:256:16:8:16:200", "ivf-pq:256:16:8:16:0", "hnsw:32:40:64",
                        "ivf-pq:256:16:8:16:200:seed=3"})
    EXPECT_EQ(MakeIndex(s, kDim)->name(), s);
  for (const char* bad : {"ivf-flat:128", "ivf-flat:4:8", "ivf-pq:256:7:8:16:0", "ivf-pq:256:16:20:16:0",
                          "hnsw:0:40:64", "ivf-pq:256:16:8:16:-1", "ivf-flat:x:1"})
    EXPECT_THROW(MakeIndex(bad, kDim), ConfigError) << bad;
  // Too few vectors to train: a named error.
  auto idx = MakeIndex("ivf-flat:128:4", kDim);
  const std::vector<float> few = Clustered(50, 5, 3);
  EXPECT_THROW(idx->Add(few.data(), 50), InputError);
}

TEST(ApproxSpec, PqStorageIsItsCodes) {
  if (!HaveFaiss()) GTEST_SKIP() << "built without faiss";
  const std::vector<float> db = Clustered(4000, 100, 4);
  for (int rerank : {0, 50}) {
    auto idx = MakeIndex("ivf-pq:32:8:8:4:" + std::to_string(rerank), kDim);
    idx->Add(db.data(), 4000);
    // 8 one-byte codes + an 8-byte id per vector, 32 coarse centroids, 8 x 256 sub-centroids of 8 floats.
    EXPECT_EQ(idx->StorageBytes(), 4000u * (8 + 8) + 32u * kDim * 4 + 8u * 256 * 8 * 4);
  }
}

}  // namespace
}  // namespace vpr
