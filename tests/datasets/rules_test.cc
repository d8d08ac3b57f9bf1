#include <gtest/gtest.h>

#include <random>

#include "datasets/ground_truth_rules.h"
#include "layouts.h"
#include "test_support.h"

namespace vpr {
namespace {

Points MakePoints(const std::vector<test::Pos>& p, int dim) {
  Points out;
  out.dim = dim;
  for (const auto& x : p) {
    out.xyz.push_back(x.x);
    if (dim >= 2) out.xyz.push_back(x.y);
    if (dim >= 3) out.xyz.push_back(x.z);
  }
  return out;
}

TEST(RadiusNeighbors, HandCheckedInclusiveRadius) {
  // Query at the origin; points at distance 0, 3, 5 (exactly the radius), 5.0001 and (3, 4) = 5.
  const std::vector<test::Pos> db = {{0, 0}, {3, 0}, {5, 0}, {5.0001, 0}, {3, 4}, {-4, -3}};
  const auto r = RadiusNeighbors(MakePoints(db, 2), MakePoints({{0, 0}}, 2), 5.0, "test");
  EXPECT_EQ(r[0], (std::vector<int64_t>{0, 1, 2, 4, 5}));
  // Radius 0 finds exact coincidences only.
  const auto z = RadiusNeighbors(MakePoints(db, 2), MakePoints({{3, 0}, {1, 1}}, 2), 0.0, "test");
  EXPECT_EQ(z[0], (std::vector<int64_t>{1}));
  EXPECT_TRUE(z[1].empty());
}

TEST(RadiusNeighbors, AgreesWithBruteForce2DAnd3D) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 200);
  for (int dim : {2, 3}) {
    std::vector<test::Pos> db(500), q(100);
    for (auto& p : db) p = {584000 + u(rng), 4477000 + u(rng), u(rng) / 10};
    for (auto& p : q) p = {584000 + u(rng), 4477000 + u(rng), u(rng) / 10};
    // Some database points exactly on a query's circle, in the grid's neighbouring cells.
    db.push_back({q[0].x + 25, q[0].y, q[0].z});
    db.push_back({q[1].x, q[1].y - 25, q[1].z});
    const auto got = RadiusNeighbors(MakePoints(db, dim), MakePoints(q, dim), 25.0, "test");
    const auto want = test::BrutePositives(db, q, 25.0, dim);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < q.size(); ++i) EXPECT_EQ(got[i], want[i]) << "dim " << dim << " query " << i;
    EXPECT_NE(std::find(got[0].begin(), got[0].end(), 500), got[0].end());
    EXPECT_NE(std::find(got[1].begin(), got[1].end(), 501), got[1].end());
  }
}

TEST(RadiusNeighbors, RejectsBadInput) {
  Points a = MakePoints({{0, 0}}, 2), b = MakePoints({{0, 0, 0}}, 3);
  EXPECT_THROW_WITH(RadiusNeighbors(a, b, 1.0, "ds x"), "ds x", "same dimension");
  Points nan = MakePoints({{std::nan(""), 0}}, 2);
  EXPECT_THROW_WITH(RadiusNeighbors(nan, a, 1.0, "ds x"), "database point 0", "non-finite");
  EXPECT_THROW_WITH(RadiusNeighbors(a, a, -1.0, "ds x"), "radius must be >= 0");
}

TEST(VgNames, UtmFromFields) {
  const auto [e, n] = VgUtm("database/@0584210.90@4477126.56@17@T@040.44110@-079.99645@000829@00@@@@@201407@@.jpg");
  EXPECT_DOUBLE_EQ(e, 584210.90);
  EXPECT_DOUBLE_EQ(n, 4477126.56);
  const auto [e2, n2] = VgUtm("@0@1367000@@@@@1367@@@@@@@@.jpg");  // AmsterTime's VG names
  EXPECT_DOUBLE_EQ(e2, 0.0);
  EXPECT_DOUBLE_EQ(n2, 1367000.0);
  EXPECT_THROW_WITH(VgUtm("000829_pitch1_yaw1.jpg"), "000829_pitch1_yaw1.jpg", "not a VG-style name");
  EXPECT_THROW_WITH(VgUtm("@abc@12@x.jpg"), "easting (field 1)", "abc");
}

TEST(FrameWindow, ClipsToTheDatabase) {
  const auto w = FrameWindow(4, 4, 1);
  EXPECT_EQ(w[0], (std::vector<int64_t>{0, 1}));
  EXPECT_EQ(w[1], (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(w[3], (std::vector<int64_t>{2, 3}));
  const auto z = FrameWindow(3, 2, 0);  // more queries than frames: the last query has none
  EXPECT_EQ(z[1], (std::vector<int64_t>{1}));
  EXPECT_TRUE(z[2].empty());
}

TEST(Reindex, MapsQueriesAndDatabaseToNaturalOrder) {
  // Original order: db {b10, b2, b1}, queries {q2, q1}; natural: db {b1, b2, b10}, queries {q1, q2}.
  const std::vector<std::string> db = {"b10.jpg", "b2.jpg", "b1.jpg"}, q = {"q2.jpg", "q1.jpg"};
  const auto od = NaturalOrder(db), oq = NaturalOrder(q);
  EXPECT_EQ(od, (std::vector<size_t>{2, 1, 0}));
  // q2 -> {b10, b1} = original {0, 2}; q1 -> {b2} = original {1}.
  const auto r = Reindex({{0, 2}, {1}}, oq, od, "test");
  EXPECT_EQ(r[0], (std::vector<int64_t>{1}));     // q1 -> b2 (natural 1)
  EXPECT_EQ(r[1], (std::vector<int64_t>{0, 2}));  // q2 -> b1, b10
  EXPECT_THROW_WITH(Reindex({{3}, {}}, oq, od, "gt.npy"), "gt.npy", "database index 3", "outside [0, 3)");
}

}  // namespace
}  // namespace vpr
