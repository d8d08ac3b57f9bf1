// Parity with the reference's faiss IndexFlatL2 top-50 (fixture tests/data/segvlad-reference/dev, README
// "Parity notes" 5 and "Ties in this set"): for every order 0..3, with and without PCA, search k = 200 over the
// db SuperSegment descriptors, keep the first 50, and compare with faiss_D / faiss_I. Distances must agree to
// 1e-5 and labels must be equal except for permutations inside groups of exactly equal faiss_D values; beyond
// that, FlatL2Index reproduces faiss_D bit for bit and faiss_I exactly, and the test checks that too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "io/hdf5.h"
#include "search/flat_index.h"
#include "test_support.h"

namespace vpr {
namespace {

constexpr int kSearchK = 200;  // what the reference asks faiss for
constexpr int kKept = 50;      // what it stores and uses

struct Counts {
  int64_t rows_differing = 0;     // rows whose label multiset differs inside some tie group
  int64_t entries_differing = 0;  // positions whose label differs from faiss (ties included)
  int64_t max_dist_violations = 0;
  double max_abs_dist_diff = 0.0;
};

std::vector<float> ToFloat(const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); }

Counts CompareRun(const h5::File& f, int order, bool pca) {
  const std::string o = std::to_string(order);
  std::vector<float> db, q;
  h5::DatasetInfo info;
  if (pca) {
    // float64 in the file; faiss received them cast to float32.
    db = ToFloat(f.ReadDoubles("pca/o" + o + "/db_proj_l2", &info));
    q = ToFloat(f.ReadDoubles("pca/o" + o + "/q_proj_l2"));
  } else {
    db = f.ReadFloats("vlad/o" + o + "/db", &info);
    q = f.ReadFloats("vlad/o" + o + "/q");
  }
  const int d = static_cast<int>(info.dims.at(1));
  const int64_t nq = static_cast<int64_t>(q.size()) / d;
  const std::string run = "retrieval/o" + o + (pca ? "_pca" : "_nopca");
  h5::DatasetInfo ri;
  const std::vector<int64_t> ref_i = f.ReadInt64s(run + "/faiss_I", &ri);
  const std::vector<float> ref_d = f.ReadFloats(run + "/faiss_D");
  EXPECT_EQ(ri.dims, (std::vector<int64_t>{nq, kKept})) << run;

  FlatL2Index index(d);
  index.Add(db.data(), static_cast<int64_t>(db.size()) / d);
  const SearchResult r = index.Search(q.data(), nq, kSearchK);

  Counts c;
  for (int64_t i = 0; i < nq; ++i) {
    bool row_bad = false;
    for (int j = 0; j < kKept; ++j) {
      const double diff = std::abs(double(r.distance(i, j)) - double(ref_d[i * kKept + j]));
      c.max_abs_dist_diff = std::max(c.max_abs_dist_diff, diff);
      if (diff > 1e-5) ++c.max_dist_violations;
      if (r.label(i, j) != ref_i[i * kKept + j]) ++c.entries_differing;
    }
    // Groups of exactly equal faiss distances: same label sets.
    for (int j0 = 0; j0 < kKept;) {
      int j1 = j0 + 1;
      while (j1 < kKept && ref_d[i * kKept + j1] == ref_d[i * kKept + j0]) ++j1;
      std::multiset<int64_t> theirs(ref_i.begin() + i * kKept + j0, ref_i.begin() + i * kKept + j1);
      std::multiset<int64_t> ours;
      for (int j = j0; j < j1; ++j) ours.insert(r.label(i, j));
      if (ours != theirs) row_bad = true;
      j0 = j1;
    }
    c.rows_differing += row_bad;
  }
  return c;
}

TEST(SearchParity, FlatMatchesReferenceFaissTop50) {
  const fs::path path = test::SegvladDevDir() / "reference_outputs.h5";
  if (!fs::exists(path)) GTEST_SKIP() << "fixture missing: " << path;
  const h5::File f = h5::File::OpenRead(path);
  for (int order = 0; order <= 3; ++order)
    for (bool pca : {true, false}) {
      const Counts c = CompareRun(f, order, pca);
      const std::string run = fmt::format("o{}_{}", order, pca ? "pca" : "nopca");
      EXPECT_EQ(c.max_dist_violations, 0) << run << ": max |dD| = " << c.max_abs_dist_diff;
      EXPECT_EQ(c.rows_differing, 0) << run << ": rows with labels differing outside tie groups";
      // Stronger, and what FlatL2Index delivers: the reference's distances bit for bit (its faiss used netlib
      // BLAS, whose index-order sums FlatL2Index reproduces), hence also the same tie order.
      EXPECT_EQ(c.max_abs_dist_diff, 0.0) << run;
      EXPECT_EQ(c.entries_differing, 0) << run;
      // Printed so the fixture comparison can be quoted (entries_differing counts tie permutations too).
      std::printf("[parity] %-9s max|dD| %.3g, label entries differing %lld, rows differing outside ties %lld\n",
                  run.c_str(), c.max_abs_dist_diff, static_cast<long long>(c.entries_differing),
                  static_cast<long long>(c.rows_differing));
    }
}

}  // namespace
}  // namespace vpr
