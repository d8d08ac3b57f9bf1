// ivf-gemm (search/ivf_index.h) against exact search on clustered synthetic data: its recall at a stated
// value, every list probed = the flat index bit for bit, the same results at 1 and 2 threads and at any tile
// and block sizes, padding, spec round trips and errors; NPROBE chosen for a recall (recall=R) against an
// independent computation of the tuning's sample recall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "search/approx_support.h"
#include "search/index.h"
#include "search/ivf_index.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

using approx_test::kDim;
constexpr int kK = 10;

using approx_test::Clustered;
using approx_test::Recall;

struct Data {
  std::vector<float> db, q;
  SearchResult exact;
};

// 6,000 database rows (with 200 exact duplicates, so that equal distances occur) and 300 queries.
const Data& TestData() {
  static const Data data = [] {
    Data d;
    d.db = Clustered(6000, 150, 1);
    std::copy_n(d.db.begin(), 200 * kDim, d.db.begin() + 5800 * kDim);
    d.q = Clustered(300, 150, 2);
    auto flat = MakeIndex("flat", kDim, 1);
    flat->Add(d.db.data(), 6000);
    d.exact = flat->Search(d.q.data(), 300, kK);
    return d;
  }();
  return data;
}

SearchResult BuildAndSearch(Index& idx, const Data& d, int adds = 1) {
  const int64_t n = static_cast<int64_t>(d.db.size()) / kDim, part = n / adds;
  for (int a = 0; a < adds; ++a) {
    const int64_t b = a * part, e = a + 1 == adds ? n : b + part;
    idx.Add(d.db.data() + b * kDim, e - b);
  }
  EXPECT_EQ(idx.size(), n);
  return idx.Search(d.q.data(), static_cast<int64_t>(d.q.size()) / kDim, kK);
}

SearchResult BuildAndSearch(const std::string& spec, int threads, int adds = 1) {
  auto idx = MakeIndex(spec, kDim, threads);
  return BuildAndSearch(*idx, TestData(), adds);
}

TEST(IvfGemm, MeetsItsRecallAtAQuarterOfTheLists) {
  const Data& d = TestData();
  const SearchResult r = BuildAndSearch("ivf-gemm:64:16", 2);
  const double recall = Recall(r, d.exact);
  RecordProperty("recall_at_10", std::to_string(recall));
  EXPECT_GE(recall, 0.999);  // measured: 1.0
  for (int64_t q = 0; q < r.nq; ++q)
    for (int j = 1; j < kK; ++j) EXPECT_LE(r.distance(q, j - 1), r.distance(q, j)) << "row " << q;
  const double recall4 = Recall(BuildAndSearch("ivf-gemm:64:4", 2), d.exact);
  RecordProperty("recall_at_10_nprobe_4", std::to_string(recall4));
  EXPECT_GE(recall4, 0.995);  // measured: 0.99967
}

TEST(IvfGemm, EveryListProbedIsTheFlatIndexBitForBit) {
  const Data& d = TestData();
  for (int adds : {1, 3}) {
    const SearchResult r = BuildAndSearch("ivf-gemm:32:32", 2, adds);
    EXPECT_EQ(r.labels, d.exact.labels) << adds << " Adds";
    EXPECT_EQ(r.distances, d.exact.distances) << adds << " Adds";
  }
  // The same lists with all of them probed later.
  IvfGemmIndex idx(kDim, IvfGemmOptions{.nlist = 32, .nprobe = 2});
  const SearchResult few = BuildAndSearch(idx, d);
  idx.SetNprobe(32);
  const SearchResult all = idx.Search(d.q.data(), 300, kK);
  EXPECT_EQ(all.labels, d.exact.labels);
  EXPECT_NE(few.labels, d.exact.labels);
  EXPECT_THROW(idx.SetNprobe(33), ConfigError);
}

TEST(IvfGemm, IdenticalAcrossThreadCountsTilesBlocksAndBatches) {
  const Data& d = TestData();
  const SearchResult one = BuildAndSearch("ivf-gemm:64:8", 1), two = BuildAndSearch("ivf-gemm:64:8", 2);
  EXPECT_EQ(one.labels, two.labels);
  EXPECT_EQ(one.distances, two.distances);
  IvfGemmOptions o{.nlist = 64, .nprobe = 8, .threads = 2, .query_tile = 37, .block_rows = 5, .block_cols = 16};
  IvfGemmIndex small(kDim, o);
  const SearchResult tiled = BuildAndSearch(small, d);
  EXPECT_EQ(tiled.labels, one.labels);
  EXPECT_EQ(tiled.distances, one.distances);
  // Queries one at a time.
  for (int64_t q = 0; q < 300; q += 23) {
    const SearchResult single = small.Search(d.q.data() + q * kDim, 1, kK);
    for (int j = 0; j < kK; ++j) {
      EXPECT_EQ(single.label(0, j), one.label(q, j)) << "query " << q;
      EXPECT_EQ(single.distance(0, j), one.distance(q, j)) << "query " << q;
    }
  }
  // Another seed: other lists, same contract.
  EXPECT_EQ(BuildAndSearch("ivf-gemm:64:8:seed=7", 1).labels, BuildAndSearch("ivf-gemm:64:8:seed=7", 2).labels);
}

TEST(IvfGemm, PadsRowsWhoseListsHoldFewerThanK) {
  const std::vector<float> db = Clustered(40, 4, 3), q = Clustered(5, 4, 4);
  auto idx = MakeIndex("ivf-gemm:8:1", kDim, 2);
  idx->Add(db.data(), 40);
  const int k = 30;
  const SearchResult r = idx->Search(q.data(), 5, k);
  for (int64_t i = 0; i < 5; ++i) {
    int found = 0;
    while (found < k && r.label(i, found) >= 0) ++found;
    EXPECT_LT(found, k) << "query " << i;  // no list of 40 vectors in 8 lists holds 30
    EXPECT_GE(found, 1) << "query " << i;
    for (int j = found; j < k; ++j) {
      EXPECT_EQ(r.label(i, j), -1);
      EXPECT_EQ(r.distance(i, j), std::numeric_limits<float>::infinity());
    }
  }
  EXPECT_EQ(idx->StorageBytes(), 40u * (kDim * 4 + 4 + 8) + 8u * (kDim * 4 + 4));
}

// Mean recall@k of the database rows `ids` searched as queries, each without itself, in `approx` against the flat
// index: the tuning's measure, computed independently of it.
double NaiveSampleRecall(const Data& d, const std::vector<int64_t>& ids, const Index& approx, int k) {
  auto flat = MakeIndex("flat", kDim, 1);
  flat->Add(d.db.data(), static_cast<int64_t>(d.db.size()) / kDim);
  double hit = 0, wanted = 0;
  for (int64_t id : ids) {
    const SearchResult e = flat->Search(d.db.data() + id * kDim, 1, k + 1), a = approx.Search(d.db.data() + id * kDim, 1, k + 1);
    std::vector<int64_t> ev, av;  // real neighbours only (no padding), without the row itself
    for (int j = 0; j <= k; ++j) {
      if (e.label(0, j) >= 0 && e.label(0, j) != id && static_cast<int>(ev.size()) < k) ev.push_back(e.label(0, j));
      if (a.label(0, j) >= 0 && a.label(0, j) != id && static_cast<int>(av.size()) < k) av.push_back(a.label(0, j));
    }
    wanted += static_cast<double>(ev.size());
    for (int64_t l : av) hit += std::count(ev.begin(), ev.end(), l) > 0;
  }
  return hit / wanted;
}

TEST(IvfGemmTuned, ChoosesTheSmallestNprobeReachingTheRecall) {
  const Data& d = TestData();
  IvfGemmIndex tuned(kDim, IvfGemmOptions{.nlist = 64, .recall = 0.9995, .tune_rows = 300, .threads = 2});
  const SearchResult r = BuildAndSearch(tuned, d);
  const IvfGemmIndex::Probe p = tuned.ProbeFor(kK);
  const std::vector<int64_t> sample = tuned.TuningSample();
  ASSERT_EQ(static_cast<int64_t>(sample.size()), 300);
  EXPECT_EQ(p.sample_rows, 300);
  RecordProperty("tuned_nprobe", std::to_string(p.nprobe));
  ASSERT_GT(p.nprobe, 1);  // measured: 3 on these 150 clusters in 64 lists
  ASSERT_LT(p.nprobe, 64);
  // The same lists at fixed NPROBE: recall grows with NPROBE, and the chosen one is the first at 0.9995.
  IvfGemmIndex fixed(kDim, IvfGemmOptions{.nlist = 64, .nprobe = 1, .threads = 2});
  BuildAndSearch(fixed, d);
  double last = 0;
  for (int np : std::set<int>{1, 2, p.nprobe - 1, p.nprobe, p.nprobe + 1, 64}) {
    if (np < 1 || np > 64) continue;
    fixed.SetNprobe(np);
    const double naive = NaiveSampleRecall(d, sample, fixed, kK);
    EXPECT_NEAR(tuned.SampleRecall(kK, np), naive, 1e-12) << "NPROBE " << np;
    EXPECT_GE(naive, last) << "NPROBE " << np;
    last = naive;
    if (np == p.nprobe) {
      EXPECT_NEAR(p.sample_recall, naive, 1e-12);
      EXPECT_GE(naive, 0.9995);
    }
    if (np == p.nprobe - 1) {
      EXPECT_LT(naive, 0.9995);
    }
  }
  // Its searches are the fixed index's at the chosen NPROBE, bit for bit.
  fixed.SetNprobe(p.nprobe);
  const SearchResult f = fixed.Search(d.q.data(), 300, kK);
  EXPECT_EQ(r.labels, f.labels);
  EXPECT_EQ(r.distances, f.distances);
}

TEST(IvfGemmTuned, SameChoiceAtAnyThreadCountAndRetunedAfterAdd) {
  const Data& d = TestData();
  const SearchResult one = BuildAndSearch("ivf-gemm:64:recall=0.97", 1), two = BuildAndSearch("ivf-gemm:64:recall=0.97", 2);
  EXPECT_EQ(one.labels, two.labels);
  EXPECT_EQ(one.distances, two.distances);
  // recall = 1: the NPROBE at which the sample finds its whole exact top-k, and its searches are that NPROBE's.
  IvfGemmIndex all(kDim, IvfGemmOptions{.nlist = 32, .recall = 1, .threads = 2});
  const SearchResult r1 = BuildAndSearch(all, d);
  const int p1 = all.ProbeFor(kK).nprobe;
  EXPECT_EQ(all.SampleRecall(kK, p1), 1.0);
  if (p1 > 1) {
    EXPECT_LT(all.SampleRecall(kK, p1 - 1), 1.0);
  }
  IvfGemmIndex fixed(kDim, IvfGemmOptions{.nlist = 32, .nprobe = p1, .threads = 2});
  EXPECT_EQ(BuildAndSearch(fixed, d).labels, r1.labels);
  // A second Add tunes again, on a sample of the larger database.
  IvfGemmIndex idx(kDim, IvfGemmOptions{.nlist = 16, .recall = 0.9, .tune_rows = 1000, .threads = 2});
  idx.Add(d.db.data(), 500);
  EXPECT_EQ(idx.ProbeFor(kK).sample_rows, 500);
  idx.Add(d.db.data() + 500 * kDim, 5500);
  EXPECT_EQ(idx.ProbeFor(kK).sample_rows, 1000);
  // SetNprobe turns tuning off.
  idx.SetNprobe(4);
  EXPECT_EQ(idx.ProbeFor(kK).nprobe, 4);
  EXPECT_EQ(idx.name(), "ivf-gemm:16:4");
}

// A database of fewer than k + 1 vectors: the exact top-k is padded, and padding is neither wanted nor found,
// so NPROBE 1 (a quarter of the 40 vectors) is far from recall 1 and recall = 1 needs every list.
TEST(IvfGemmTuned, PaddingIsNotAHit) {
  const std::vector<float> db = Clustered(40, 4, 3);
  IvfGemmIndex idx(kDim, IvfGemmOptions{.nlist = 4, .recall = 1, .threads = 2});
  idx.Add(db.data(), 40);
  const int k = 60;
  EXPECT_LT(idx.SampleRecall(k, 1), 0.5);  // about 9 of the 39 others
  EXPECT_EQ(idx.SampleRecall(k, 4), 1.0);
  EXPECT_EQ(idx.ProbeFor(k).nprobe, 4);
  // An empty database has nothing to measure.
  IvfGemmIndex empty(kDim, IvfGemmOptions{.nlist = 4, .recall = 0.9, .threads = 2});
  EXPECT_EQ(empty.ProbeFor(k).nprobe, 4);
}

TEST(IvfGemmSpec, RoundTripsAndErrors) {
  for (const char* s : {"ivf-gemm:128:4", "ivf-gemm:4096:32", "ivf-gemm:16:16:seed=3", "ivf-gemm:2048:recall=0.95",
                        "ivf-gemm:64:recall=1:seed=3", "ivf-gemm:64:recall=0.999"})
    EXPECT_EQ(MakeIndex(s, kDim)->name(), s);
  EXPECT_EQ(MakeIndex("ivf-gemm:16:2:seed=42", kDim)->name(), "ivf-gemm:16:2");  // the default seed
  for (const char* bad : {"ivf-gemm", "ivf-gemm:128", "ivf-gemm:4:8", "ivf-gemm:0:1", "ivf-gemm:x:1",
                          "ivf-gemm:8:2:3", "ivf-gemm:8:2:seed=x", "ivf-gemm:8:-2", "ivf-gemm:8:recall=0",
                          "ivf-gemm:8:recall=1.5", "ivf-gemm:8:recall=", "ivf-gemm:8:recall=x", "ivf-gemm:8:recall=nan"})
  {
    EXPECT_THROW(MakeIndex(bad, kDim), ConfigError) << bad;
    EXPECT_THROW_WITH(MakeIndex(bad, kDim), bad);
  }
  auto idx = MakeIndex("ivf-gemm:128:4", kDim);
  const std::vector<float> few = Clustered(50, 5, 3);
  EXPECT_THROW(idx->Add(few.data(), 50), InputError);
  EXPECT_THROW_WITH(idx->Add(few.data(), 50), "ivf-gemm:128:4", "50");
  EXPECT_THROW(idx->Search(few.data(), 1, 0), ConfigError);
}

}  // namespace
}  // namespace vpr
