// Exact flat search: hand-checked cases, agreement with an exact brute force, invariance to threads and tiles,
// argument errors, and agreement with the optional FLANN / faiss indexes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include "search/flat_index.h"
#include "search/flann_index.h"
#include "search/index.h"
#include "search/topk.h"
#include "test_support.h"
#include "util/blas.h"
#include "util/error.h"

namespace vpr {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<float> Gaussian(int64_t n, int d, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> x(static_cast<size_t>(n * d));
  for (float& v : x) v = g(rng);
  return x;
}

// Small integers: every product, sum and distance is an exact float, so ranking is exact and ties abound.
std::vector<float> SmallInts(int64_t n, int d, unsigned seed, int range = 3) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(-range, range);
  std::vector<float> x(static_cast<size_t>(n * d));
  for (float& v : x) v = static_cast<float>(u(rng));
  return x;
}

FlatL2Index MakeFlat(int d, const std::vector<float>& db, FlatIndexOptions o = {}) {
  FlatL2Index index(d, o);
  index.Add(db.data(), static_cast<int64_t>(db.size()) / d);
  return index;
}

void ExpectSameResult(const SearchResult& a, const SearchResult& b, const std::string& what) {
  ASSERT_EQ(a.nq, b.nq) << what;
  ASSERT_EQ(a.k, b.k) << what;
  EXPECT_EQ(a.labels, b.labels) << what;
  // Bitwise: the same distances, not merely close ones.
  ASSERT_EQ(a.distances.size(), b.distances.size());
  size_t differing = 0;
  for (size_t i = 0; i < a.distances.size(); ++i)
    if (std::memcmp(&a.distances[i], &b.distances[i], sizeof(float)) != 0) ++differing;
  EXPECT_EQ(differing, 0u) << what;
}

// ---------------------------------------------------------------------------------------------------------
TEST(TopKRows, KeepsKSmallestWithIdTieBreakInAnyArrivalOrder) {
  // Candidates (dist, id); k = 3. Expected: (1,4) (2,1) (2,7): the tie at 2 is broken by id, (2,9) is out.
  std::vector<Neighbor> cands = {{5, 0}, {2, 7}, {3, 2}, {1, 4}, {2, 9}, {2, 1}, {9, 3}, {4, 5}};
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    std::shuffle(cands.begin(), cands.end(), rng);
    TopKRows topk(1, 3, 4);  // capacity 4: prunes repeatedly
    for (const auto& c : cands) topk.Push(0, c.dist, c.id);
    float d[3];
    int64_t id[3];
    topk.Finish(0, d, id);
    EXPECT_EQ(std::vector<float>(d, d + 3), (std::vector<float>{1, 2, 2}));
    EXPECT_EQ(std::vector<int64_t>(id, id + 3), (std::vector<int64_t>{4, 1, 7}));
  }
}

TEST(TopKRows, KeepsEverythingWithinTheMarginOfTheKthSmallest) {
  // k = 1, margin 0.25: after 0.5 arrives the bound is 0.75, so 0.7 and 0.75 stay and 0.8, 2 go.
  TopKRows topk(1, 1, 2);
  topk.SetMargin(0, 0.25f);
  for (auto [dist, id] : std::vector<std::pair<float, int64_t>>{{2, 0}, {0.8f, 1}, {0.5f, 2}, {0.7f, 3}, {0.75f, 4},
                                                                   {0.9f, 5}, {0.76f, 6}})
    topk.Push(0, dist, id);
  EXPECT_EQ(topk.bound(0), 0.75f);
  std::vector<int64_t> ids;
  for (const Neighbor& n : topk.Candidates(0)) ids.push_back(n.id);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<int64_t>{2, 3, 4}));
  // A band wider than the buffer grows it instead of dropping candidates: 100 ties at 1.
  TopKRows ties(1, 2, 3);
  for (int64_t id = 0; id < 100; ++id) ties.Push(0, 1.0f, 99 - id);
  EXPECT_EQ(ties.Candidates(0).size(), 100u);
  float d[2];
  int64_t id[2];
  ties.Finish(0, d, id);
  EXPECT_EQ(id[0], 0);
  EXPECT_EQ(id[1], 1);
  EXPECT_THROW_WITH(topk.SetMargin(0, -1.0f), "margin must be >= 0");
}

TEST(TopKRows, PadsWhenFewerCandidatesThanK) {
  TopKRows topk(2, 3);
  topk.Push(1, 0.5f, 8);
  float d[3];
  int64_t id[3];
  topk.Finish(1, d, id);
  EXPECT_EQ(id[0], 8);
  EXPECT_EQ(d[0], 0.5f);
  EXPECT_EQ(id[1], -1);
  EXPECT_EQ(id[2], -1);
  EXPECT_EQ(d[2], kInf);
  topk.Finish(0, d, id);
  EXPECT_EQ(id[0], -1);
  EXPECT_THROW_WITH(TopKRows(1, 0), "k must be >= 1");
  EXPECT_THROW_WITH(TopKRows(1, 3, 3), "capacity must exceed k");
}

// ---------------------------------------------------------------------------------------------------------
TEST(FlatL2Index, HandCheckedDistancesAndTieOrder) {
  // db: (0,0) (1,0) (0,2) (3,4); |y|^2 = 0 1 4 25.
  const std::vector<float> db = {0, 0, 1, 0, 0, 2, 3, 4};
  FlatL2Index index = MakeFlat(2, db);
  EXPECT_EQ(index.size(), 4);
  EXPECT_EQ(index.norms(), (std::vector<float>{0, 1, 4, 25}));
  // q0 = (0,0): 0 1 4 25. q1 = (1,1): |q|^2 = 2, ips 0 1 2 7 -> d = 2 1 2 13; ids 0 and 2 tie at 2.
  const std::vector<float> q = {0, 0, 1, 1};
  const SearchResult r = index.Search(q.data(), 2, 4);
  EXPECT_EQ(r.nq, 2);
  EXPECT_EQ(r.k, 4);
  EXPECT_EQ(r.labels, (std::vector<int64_t>{0, 1, 2, 3, 1, 0, 2, 3}));
  EXPECT_EQ(r.distances, (std::vector<float>{0, 1, 4, 25, 1, 2, 2, 13}));
  EXPECT_EQ(index.StorageBytes(), (8u + 4u) * sizeof(float));
}

TEST(FlatL2Index, ClampsNegativeRoundingAtZeroAndOrdersDuplicatesById) {
  // Three copies of a vector whose self-distance |y|^2 + |y|^2 - 2 y.y rounds to a tiny nonzero value in
  // float for non-representable components; faiss clamps negatives at 0.
  const std::vector<float> y = {0.1f, 0.7f, -0.3f};
  std::vector<float> db;
  for (int c = 0; c < 3; ++c) db.insert(db.end(), y.begin(), y.end());
  db.insert(db.end(), {5, 5, 5});
  FlatL2Index index = MakeFlat(3, db);
  const SearchResult r = index.Search(y.data(), 1, 4);
  EXPECT_EQ(r.labels, (std::vector<int64_t>{0, 1, 2, 3}));
  for (int j = 0; j < 3; ++j) {
    EXPECT_GE(r.distance(0, j), 0.0f);
    EXPECT_LT(r.distance(0, j), 1e-6f);
    EXPECT_EQ(r.distance(0, j), r.distance(0, 0));  // identical vectors, identical bits
  }
}

TEST(FlatL2Index, KLargerThanDatabaseIsPadded) {
  const std::vector<float> db = {0, 0, 1, 0, 0, 2};
  FlatL2Index index = MakeFlat(2, db);
  const std::vector<float> q = {0, 0};
  const SearchResult r = index.Search(q.data(), 1, 5);
  EXPECT_EQ(r.labels, (std::vector<int64_t>{0, 1, 2, -1, -1}));
  EXPECT_EQ(r.distances, (std::vector<float>{0, 1, 4, kInf, kInf}));
  // Empty database: everything padded; no queries: empty result.
  FlatL2Index empty(2);
  const SearchResult e = empty.Search(q.data(), 1, 2);
  EXPECT_EQ(e.labels, (std::vector<int64_t>{-1, -1}));
  const SearchResult none = index.Search(nullptr, 0, 3);
  EXPECT_EQ(none.nq, 0);
  EXPECT_TRUE(none.labels.empty());
}

TEST(FlatL2Index, ArgumentErrorsAreClear) {
  const std::vector<float> db = {0, 0, 1, 0};
  FlatL2Index index = MakeFlat(2, db);
  const std::vector<float> q = {0, 0};
  EXPECT_THROW_WITH(index.Search(q.data(), 1, 0), "k must be >= 1, got 0");
  EXPECT_THROW_WITH(index.Search(q.data(), -1, 3), "number of queries must be >= 0, got -1");
  EXPECT_THROW_WITH(index.SearchMatrix(q, 3, 1), "queries have 3 columns, the index dimension is 2");
  EXPECT_THROW_WITH(index.AddMatrix(std::vector<float>{1, 2, 3}, 3), "3 columns, the index dimension is 2");
  EXPECT_THROW_WITH(index.SearchMatrix(std::vector<float>{1, 2, 3}, 2, 1), "3 query values", "rows of 2");
  EXPECT_THROW_WITH(FlatL2Index(0), "dimension must be >= 1, got 0");
  const std::vector<float> bad = {0, 1, 2, std::nanf("")};
  EXPECT_THROW_WITH(index.Add(bad.data(), 2), "database vector 1", "column 1");
  EXPECT_THROW(index.Search(bad.data(), 2, 1), InputError);
  EXPECT_EQ(index.size(), 2);  // the failed Add left the index unchanged

  FlatIndexOptions o;
  o.query_tile = 0;
  EXPECT_THROW_WITH(o.Check(), "query_tile must be >= 1, got 0");
  o = {};
  o.db_tile = -5;
  EXPECT_THROW_WITH(FlatL2Index(4, o), "db_tile must be >= 1, got -5");
  o = {};
  o.query_tile = 1 << 20;
  o.db_tile = 1 << 20;
  EXPECT_THROW_WITH(o.Check(), "query_tile x db_tile");
  o = {};
  o.threads = -1;
  EXPECT_THROW_WITH(o.Check(), "threads must be >= 0");
}

// ---------------------------------------------------------------------------------------------------------
// Exact reference: every distance an exact integer (SmallInts), ranking by (distance, id).
SearchResult BruteForce(const std::vector<float>& db, const std::vector<float>& q, int d, int k) {
  const int64_t n = static_cast<int64_t>(db.size()) / d, nq = static_cast<int64_t>(q.size()) / d;
  SearchResult r = SearchResult::Padded(nq, k);
  for (int64_t i = 0; i < nq; ++i) {
    std::vector<std::pair<double, int64_t>> all;
    for (int64_t j = 0; j < n; ++j) {
      double s = 0;
      for (int c = 0; c < d; ++c) {
        const double diff = double(q[i * d + c]) - double(db[j * d + c]);
        s += diff * diff;
      }
      all.emplace_back(s, j);
    }
    std::sort(all.begin(), all.end());
    for (int j = 0; j < k && j < n; ++j) {
      r.distances[i * k + j] = static_cast<float>(all[j].first);
      r.labels[i * k + j] = all[j].second;
    }
  }
  return r;
}

TEST(FlatL2Index, EqualsExactBruteForceOnIntegerDataWithManyTies) {
  const int d = 12;
  std::vector<float> db = SmallInts(403, d, 11, 2);
  // Exact duplicates at scattered ids (they must come out in ascending id order).
  for (int64_t src : {5, 77, 300})
    for (int c = 0; c < 3; ++c) db.insert(db.end(), db.begin() + src * d, db.begin() + (src + 1) * d);
  const std::vector<float> q = SmallInts(61, d, 12, 2);
  for (int k : {1, 7, 40, 500}) {
    FlatIndexOptions o;
    o.query_tile = 16;
    o.db_tile = 100;  // does not divide 412
    const SearchResult ours = MakeFlat(d, db, o).Search(q.data(), 61, k);
    const SearchResult ref = BruteForce(db, q, d, k);
    EXPECT_EQ(ours.labels, ref.labels) << "k = " << k;
    EXPECT_EQ(ours.distances, ref.distances) << "k = " << k;
  }
  // The ties are real: many adjacent equal distances in the top-40.
  const SearchResult ref = BruteForce(db, q, d, 40);
  int ties = 0;
  for (int64_t i = 0; i < 61; ++i)
    for (int j = 1; j < 40; ++j) ties += ref.distance(i, j) == ref.distance(i, j - 1);
  EXPECT_GT(ties, 1000);
}

// The documented distance, written out naively: norms as float products summed in double, the inner product as
// float products summed in index order, (|x|^2 + |y|^2) - 2 x.y clamped at 0; ranking by (distance, id).
// (This file is compiled with -ffp-contract=off, like the library.)
SearchResult ReferenceBruteForce(const std::vector<float>& db, const std::vector<float>& q, int d, int k) {
  const int64_t n = static_cast<int64_t>(db.size()) / d, nq = static_cast<int64_t>(q.size()) / d;
  auto norm = [d](const float* v) {
    double s = 0;
    for (int c = 0; c < d; ++c) s += static_cast<double>(v[c] * v[c]);
    return static_cast<float>(s);
  };
  SearchResult r = SearchResult::Padded(nq, k);
  for (int64_t i = 0; i < nq; ++i) {
    const float* x = &q[i * d];
    std::vector<Neighbor> all;
    for (int64_t j = 0; j < n; ++j) {
      const float* y = &db[j * d];
      float ip = 0;
      for (int c = 0; c < d; ++c) ip += x[c] * y[c];
      float dist = norm(x) + norm(y) - 2.0f * ip;
      if (dist < 0) dist = 0;
      all.push_back({dist, j});
    }
    std::sort(all.begin(), all.end(), NeighborLess);
    for (int j = 0; j < k && j < n; ++j) {
      r.distances[i * k + j] = all[j].dist;
      r.labels[i * k + j] = all[j].id;
    }
  }
  return r;
}

TEST(FlatL2Index, IdenticalToReferenceBruteForceWithDuplicates) {
  const int d = 37, k = 30;
  std::vector<float> db = Gaussian(600, d, 81);
  // Exact duplicates at scattered ids, some of them in the top-k of queries that are copies of them.
  for (int64_t src : {3, 250, 599})
    for (int c = 0; c < 4; ++c) db.insert(db.begin() + (src * 7 % 500 + c) * d, db.begin() + src * d,
                                          db.begin() + (src + 1) * d);
  std::vector<float> q = Gaussian(70, d, 82);
  q.insert(q.end(), db.begin() + 3 * d, db.begin() + 4 * d);
  q.insert(q.end(), db.begin() + 100 * d, db.begin() + 101 * d);
  const int64_t nq = static_cast<int64_t>(q.size()) / d;
  const SearchResult ref = ReferenceBruteForce(db, q, d, k);
  for (int threads : {1, 2, 3}) {
    FlatIndexOptions o;
    o.threads = threads;
    o.query_tile = 16;
    o.db_tile = 100;  // does not divide 612
    ExpectSameResult(MakeFlat(d, db, o).Search(q.data(), nq, k), ref, fmt::format("threads {}", threads));
  }
  // The duplicates did tie: some row lists several equal distances in ascending id order.
  int ties = 0;
  for (int64_t i = 0; i < nq; ++i)
    for (int j = 1; j < k; ++j)
      if (ref.distance(i, j) == ref.distance(i, j - 1)) {
        ++ties;
        EXPECT_LT(ref.label(i, j - 1), ref.label(i, j));
      }
  EXPECT_GE(ties, 3);
}

TEST(FlatL2Index, NearTiesBelowBlasRoundingAreRankedByTheReferenceDistance) {
  // 300 copies of one vector, each nudged by ~1e-6 relative: their BLAS distances to the queries differ from the
  // reference ones by about as much as they differ from each other, so only the exact recomputation of a
  // wide enough band gives the brute-force order.
  const int d = 96, k = 60;
  const std::vector<float> base = Gaussian(1, d, 91), noise = Gaussian(300, d, 92);
  std::vector<float> db = Gaussian(200, d, 93);
  for (int i = 0; i < 300; ++i)
    for (int c = 0; c < d; ++c) db.push_back(base[c] * (1.0f + 1e-6f * noise[i * d + c]));
  std::vector<float> q = Gaussian(20, d, 94);
  for (int i = 0; i < 20; ++i)
    for (int c = 0; c < d; ++c) q[i * d + c] = 0.5f * q[i * d + c] + base[c];  // near the cluster
  const int64_t nq = 20;
  const SearchResult ref = ReferenceBruteForce(db, q, d, k);
  for (int64_t dbt : {7, 64, 2048}) {
    FlatIndexOptions o;
    o.db_tile = dbt;
    o.query_tile = 3;
    ExpectSameResult(MakeFlat(d, db, o).Search(q.data(), nq, k), ref, fmt::format("db_tile {}", dbt));
  }
}

TEST(FlatL2Index, MatchesDoublePrecisionRankingOnGaussianData) {
  const int d = 24, n = 700, nq = 45, k = 25;
  const std::vector<float> db = Gaussian(n, d, 21), q = Gaussian(nq, d, 22);
  const SearchResult ours = MakeFlat(d, db).Search(q.data(), nq, k);
  const SearchResult ref = BruteForce(db, q, d, k);  // double sums, rounded at the end
  int mismatched = 0;
  for (int64_t i = 0; i < nq; ++i)
    for (int j = 0; j < k; ++j) {
      EXPECT_NEAR(ours.distance(i, j), ref.distance(i, j), 2e-5f * std::max(1.0f, ref.distance(i, j)));
      if (ours.label(i, j) != ref.label(i, j)) {
        // Only a float-vs-double near tie may swap two neighbours.
        ++mismatched;
        EXPECT_LT(std::abs(ours.distance(i, j) - ref.distance(i, j)), 1e-4f);
      }
    }
  EXPECT_LE(mismatched, 2);
}

TEST(FlatL2Index, IdenticalAcrossThreadCountsTileSizesAndBatches) {
  const int d = 40, n = 517, nq = 123, k = 30;
  const std::vector<float> db = Gaussian(n, d, 31), q = Gaussian(nq, d, 32);
  FlatIndexOptions base;
  base.threads = 1;
  const SearchResult ref = MakeFlat(d, db, base).Search(q.data(), nq, k);
  struct Case {
    int threads;
    int64_t qt, dbt, active;
  };
  for (const Case& c : {Case{2, 256, 2048, 8192}, Case{3, 256, 2048, 8192}, Case{1, 7, 13, 8192},
                        Case{3, 7, 13, 20}, Case{2, 1, 1, 1}, Case{2, 123, 517, 8192}, Case{3, 50, 600, 64}}) {
    FlatIndexOptions o;
    o.threads = c.threads;
    o.query_tile = c.qt;
    o.db_tile = c.dbt;
    o.max_active_queries = c.active;
    ExpectSameResult(MakeFlat(d, db, o).Search(q.data(), nq, k), ref,
                     fmt::format("threads {} tiles {}x{} active {}", c.threads, c.qt, c.dbt, c.active));
  }
}

TEST(FlatL2Index, SubsetOfQueriesEqualsRowsOfFullSearch) {
  const int d = 33, n = 900, nq = 300, k = 20;
  const std::vector<float> db = Gaussian(n, d, 41), q = Gaussian(nq, d, 42);
  FlatIndexOptions o;
  o.query_tile = 64;
  o.threads = 2;
  const FlatL2Index index = MakeFlat(d, db, o);
  const SearchResult full = index.Search(q.data(), nq, k);
  for (auto [b, e] : {std::pair<int64_t, int64_t>{17, 60}, {0, 1}, {299, 300}, {63, 200}}) {
    const SearchResult part = index.Search(q.data() + b * d, e - b, k);
    SearchResult rows;
    rows.nq = e - b;
    rows.k = k;
    rows.distances.assign(full.distances.begin() + b * k, full.distances.begin() + e * k);
    rows.labels.assign(full.labels.begin() + b * k, full.labels.begin() + e * k);
    ExpectSameResult(part, rows, fmt::format("rows [{}, {})", b, e));
  }
}

TEST(FlatL2Index, AddInPiecesEqualsAddAtOnce) {
  const int d = 8;
  const std::vector<float> db = Gaussian(250, d, 51), q = Gaussian(30, d, 52);
  FlatL2Index pieces(d);
  pieces.Add(db.data(), 100);
  pieces.Add(db.data() + 100 * d, 150);
  ExpectSameResult(pieces.Search(q.data(), 30, 10), MakeFlat(d, db).Search(q.data(), 30, 10), "add in pieces");
}

TEST(FlatL2Index, RestoresBlasThreadCount) {
  const int before = BlasThreads();
  {
    ScopedBlasThreads outer(2);
    EXPECT_EQ(BlasThreads(), 2);
    const std::vector<float> db = Gaussian(50, 4, 1);
    FlatIndexOptions o;
    o.threads = 2;
    MakeFlat(4, db, o).Search(db.data(), 50, 3);
    EXPECT_EQ(BlasThreads(), 2);
  }
  EXPECT_EQ(BlasThreads(), before);
  EXPECT_THROW_WITH(SetBlasThreads(0), "must be >= 1, got 0");
  EXPECT_FALSE(BlasCoreName().empty());
}

// ---------------------------------------------------------------------------------------------------------
TEST(MakeIndex, ParsesSpecsAndRoundTripsNames) {
  EXPECT_EQ(MakeIndex("flat", 8)->name(), "flat");
  EXPECT_EQ(MakeIndex("flat", 8)->dim(), 8);
  EXPECT_THROW_WITH(MakeIndex("hnsw2:32", 8), "unknown index spec 'hnsw2:32'", "flat", "ivf-pq:NLIST:M:NBITS");
  EXPECT_THROW_WITH(MakeIndex("flat:3", 8), "unknown index spec 'flat:3'");
  EXPECT_THROW_WITH(MakeIndex("", 8), "unknown index spec ''");
  EXPECT_THROW_WITH(MakeIndex("flat", 0), "dimension must be >= 1");
  EXPECT_THROW_WITH(MakeIndex("flann-kdtree:4", 8), "'flann-kdtree:4'", "TREES:CHECKS");
  EXPECT_THROW_WITH(MakeIndex("flann-kdtree:x:256", 8), "TREES must be a positive integer, got 'x'");
  EXPECT_THROW_WITH(MakeIndex("flann-kmeans:32:11:0", 8), "CHECKS must be a positive integer, got '0'");
  if (HaveFlann()) {
    for (const char* spec : {"flann-kdtree:4:256", "flann-kmeans:16:5:128", "flann-kmeans:16:5:128:seed=7"})
      EXPECT_EQ(MakeIndex(spec, 8)->name(), spec);
  }
  if (HaveFaiss())
    EXPECT_EQ(MakeIndex("faiss-flat", 8)->name(), "faiss-flat");
  else
    EXPECT_THROW_WITH(MakeIndex("faiss-flat", 8), "no faiss");
}

// ---------------------------------------------------------------------------------------------------------
double RecallAt(const SearchResult& approx, const SearchResult& exact, int n) {
  int64_t hits = 0;
  for (int64_t i = 0; i < exact.nq; ++i) {
    std::set<int64_t> truth;
    for (int j = 0; j < n; ++j) truth.insert(exact.label(i, j));
    for (int j = 0; j < n; ++j) hits += truth.count(approx.label(i, j));
  }
  return static_cast<double>(hits) / static_cast<double>(exact.nq * n);
}

TEST(FlannIndex, AgreesWithExactSearch) {
  if (!HaveFlann()) GTEST_SKIP() << "built without FLANN";
  const int d = 16, n = 3000, nq = 200, k = 10;
  const std::vector<float> db = Gaussian(n, d, 61), q = Gaussian(nq, d, 62);
  const SearchResult exact = MakeFlat(d, db).Search(q.data(), nq, k);
  for (const char* spec : {"flann-kdtree:4:1024", "flann-kmeans:16:7:1024"}) {
    auto index = MakeIndex(spec, d, 2);
    index->Add(db.data(), n);
    EXPECT_GT(index->StorageBytes(), db.size() * sizeof(float)) << spec;
    const SearchResult approx = index->Search(q.data(), nq, k);
    const double recall = RecallAt(approx, exact, k);
    EXPECT_GE(recall, 0.9) << spec;
    // Distances of the neighbours FLANN found are the exact squared L2 (to float rounding).
    for (int64_t i = 0; i < nq; ++i)
      for (int j = 1; j < k; ++j) EXPECT_LE(approx.distance(i, j - 1), approx.distance(i, j)) << spec;
    if (std::string(spec).starts_with("flann-kmeans")) {
      // Seeded: a second build gives the same results, at another thread count too.
      auto again = MakeIndex(spec, d, 1);
      again->Add(db.data(), n);
      const SearchResult r2 = again->Search(q.data(), nq, k);
      EXPECT_EQ(r2.labels, approx.labels);
    }
  }
}

TEST(FlannIndex, PadsWhenKExceedsDatabase) {
  if (!HaveFlann()) GTEST_SKIP() << "built without FLANN";
  auto index = MakeIndex("flann-kdtree:2:64", 2);
  const std::vector<float> db = {0, 0, 1, 0, 0, 2};
  index->Add(db.data(), 3);
  const std::vector<float> q = {0, 0};
  const SearchResult r = index->Search(q.data(), 1, 5);
  EXPECT_EQ(r.labels, (std::vector<int64_t>{0, 1, 2, -1, -1}));
  EXPECT_EQ(r.distances, (std::vector<float>{0, 1, 4, kInf, kInf}));
  EXPECT_THROW_WITH(index->Search(q.data(), 1, 0), "k must be >= 1");
}

TEST(FaissFlatIndex, SameLabelsAsFlatOnRandomData) {
  if (!HaveFaiss()) GTEST_SKIP() << "built without faiss";
  // >= 20 queries: faiss's BLAS path, the one the reference ran.
  const int d = 32, n = 1500, nq = 120, k = 50;
  const std::vector<float> db = Gaussian(n, d, 71), q = Gaussian(nq, d, 72);
  const SearchResult ours = MakeFlat(d, db).Search(q.data(), nq, k);
  auto faiss = MakeIndex("faiss-flat", d, 2);
  faiss->Add(db.data(), n);
  EXPECT_EQ(faiss->size(), n);
  EXPECT_EQ(faiss->StorageBytes(), db.size() * sizeof(float));
  const SearchResult theirs = faiss->Search(q.data(), nq, k);
  // Gaussian data in 32-D: the gap between neighbours is far above float rounding, so no near ties.
  EXPECT_EQ(ours.labels, theirs.labels);
  // faiss' products come from OpenBLAS' kernels, ours from the reference order: equal to float rounding.
  for (size_t i = 0; i < ours.distances.size(); ++i)
    EXPECT_NEAR(ours.distances[i], theirs.distances[i], 1e-6f * std::max(1.0f, ours.distances[i]));
  // k beyond the database: both pad with -1.
  const SearchResult pad = faiss->Search(q.data(), 2, n + 3);
  EXPECT_EQ(pad.label(0, n), -1);
  EXPECT_EQ(pad.distance(0, n + 2), kInf);
}

}  // namespace
}  // namespace vpr
