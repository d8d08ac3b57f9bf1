// Every adapter on a tiny fixture in its real format (written here), with positives checked by hand, and
// every shipped descriptor loaded by name on a synthetic layout (the layouts of tests/datasets/layouts.h).
#include <gtest/gtest.h>

#include "datasets/dataset.h"
#include "io/npy.h"
#include "io/pickle.h"
#include "layouts.h"
#include "test_support.h"

namespace vpr {
namespace {

using P = std::vector<int64_t>;
using test::Pos;

DatasetContext Ctx(const fs::path& data_root) {
  DatasetContext c;
  c.data_root = data_root;
  c.descriptors_dir = DefaultDescriptorsDir();
  return c;
}

YAML::Node Yaml(const std::string& s) { return YAML::Load(s); }

void ExpectMatches(const Dataset& ds, const test::Layout& l) {
  EXPECT_EQ(ds.db_images, l.db_images) << ds.name;
  EXPECT_EQ(ds.q_images, l.q_images) << ds.name;
  EXPECT_EQ(ds.gt.positives, l.positives) << ds.name;
  if (!l.junk.empty()) {
    EXPECT_EQ(ds.gt.junk, l.junk) << ds.name;
  }
}

TEST(Adapters, EveryDescriptorOnItsSyntheticLayout) {
  const fs::path tmp = test::TempDir();
  for (const auto& name : test::LayoutDatasets()) {
    SCOPED_TRACE(name);
    const fs::path root = tmp / name;
    const test::Layout l = test::WriteLayout(name, root, 6, 6);
    const Dataset ds = LoadDataset(YAML::Node(name), Ctx(root));
    EXPECT_EQ(ds.name, name);
    ExpectMatches(ds, l);
    EXPECT_EQ(ds.gt.queries_without_positives, "skip");
    EXPECT_FALSE(ds.gt.rule.empty());
  }
}

TEST(Adapters, BaiduPoseFilesHandChecked) {
  const fs::path root = test::TempDir();
  // db 0 at the origin, db 1 5 m along x, db 2 20 m along x. Query 0 is 8 m above the origin: 8 m from db 0,
  // sqrt(25 + 64) = 9.43 m from db 1, sqrt(400 + 64) = 21.5 m from db 2. Query 1 at x = 10: 10, 5, 10 m
  // (inclusive radius). Query 2 far away.
  const std::vector<Pos> db = {{0, 0, 0}, {5, 0, 0}, {20, 0, 0}};
  const std::vector<Pos> q = {{0, 0, 8}, {10, 0, 0}, {100, 0, 0}};
  // Euler angles (zyx, degrees): db 1 differs from the queries by 40 deg in yaw (mean 13.3 < 20), db 2 by 90.
  test::WriteBaidu(root, db, q, {{0, 0, 0}, {40, 0, 0}, {90, 0, 0}}, {});
  const Dataset ds = LoadDataset(YAML::Node("baidu"), Ctx(root));
  EXPECT_EQ(ds.db_images, (std::vector<std::string>{"nikon_db_0.jpg", "nikon_db_1.jpg", "nikon_db_2.jpg"}));
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0, 1}, {0, 1, 2}, {}}));
  EXPECT_EQ(ds.gt.rule, "pose-3d-radius");
  EXPECT_EQ(ds.gt.radius, 10.0);
  EXPECT_EQ(ds.gt.num_with_positives(), 2u);
  const Dataset ang = LoadDataset(Yaml("{name: baidu, ground_truth: {angle_filter: true}}"), Ctx(root));
  EXPECT_EQ(ang.gt.positives, (std::vector<P>{{0, 1}, {0, 1}, {}}));
  EXPECT_EQ(ang.gt.rule, "pose-3d-radius+angle");
  fs::remove(root / "baidu/query_gt/query_1.camera");
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("baidu"), Ctx(root)), "image 'query_1.jpg' has no pose file",
                    "query_gt/query_1.camera");
}

TEST(Adapters, AmsterTimePairsByNaturalOrder) {
  const fs::path root = test::TempDir();
  test::WriteAmsterTime(root, 3);
  const Dataset ds = LoadDataset(YAML::Node("amstertime"), Ctx(root));
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0}, {1}, {2}}));
  EXPECT_EQ(ds.gt.rule, "index-pairs");
  fs::rename(root / "AmsterTime/old/0002.png", root / "AmsterTime/old/0002b.png");
  EXPECT_EQ(LoadDataset(YAML::Node("amstertime"), Ctx(root)).gt.notes, "1 pairs with different stems");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{name: amstertime, ground_truth: {check_stems: true}}"), Ctx(root)),
                    "1 index pairs do not share their stem", "'0002b.png'");
  test::TouchImages(root / "AmsterTime/old", {"0003.png"});
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("amstertime"), Ctx(root)), "3 and 4");
}

TEST(Adapters, PittsFromNamesAndFromMat) {
  const fs::path root = test::TempDir();
  // Query 0 is 20.6 m from db 0 and db 1; query 1 is 10 m from db 2 (the fixture of pitts_scipy.mat).
  const std::vector<Pos> db = {{584210, 4477126}, {584220, 4477126}, {584300, 4477126}};
  const std::vector<Pos> q = {{584215, 4477146}, {584290, 4477126}};
  const test::Layout l = test::WritePitts30k(root, db, q, true);
  const Dataset a = LoadDataset(YAML::Node("pitts30k"), Ctx(root));
  EXPECT_EQ(a.gt.positives, (std::vector<P>{{0, 1}, {2}}));
  EXPECT_EQ(a.gt.source, "VG file names (@easting@northing@...)");
  const Dataset b = LoadDataset(Yaml("{name: pitts30k, ground_truth: {source: mat}}"), Ctx(root));
  EXPECT_EQ(b.db_images, a.db_images);
  EXPECT_EQ(b.gt.positives, a.gt.positives);
  EXPECT_EQ(b.gt.notes, "posDistThr in the .mat: 25");
  // The raw-name .mat written by scipy (raw Pittsburgh names, no VG fields), without image folders.
  const std::string mat = (test::DataDir() / "datasets" / "pitts_scipy.mat").string();
  const Dataset c = LoadDataset(Yaml("{name: pitts30k, db_images: null, q_images: null, ground_truth: {source: mat, "
                                     "mat: " + mat + "}}"),
                                Ctx(root));
  EXPECT_EQ(c.db_images, (std::vector<std::string>{"000829_pitch1_yaw1.jpg", "000829_pitch1_yaw2.jpg",
                                                   "001000_pitch1_yaw1.jpg"}));
  EXPECT_EQ(c.q_images, (std::vector<std::string>{"000546_pitch1_yaw1.jpg", "000546_pitch1_yaw2.jpg"}));
  EXPECT_EQ(c.gt.positives, (std::vector<P>{{0, 1}, {2}}));
}

TEST(Adapters, SfxlVgNames) {
  const fs::path root = test::TempDir();
  const test::Layout l = test::WriteSfxl(root, {{0, 0}, {0, 25}, {0, 60}}, {{0, 0}, {0, 50}});
  const Dataset ds = LoadDataset(YAML::Node("sfxl"), Ctx(root));
  EXPECT_EQ(ds.gt.positives, l.positives);
  // Natural order of the VG names puts @0.00@0.00 before @0.00@25.00 before @0.00@60.00.
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0, 1}, {1, 2}}));
  EXPECT_EQ(ds.sam_width, 256);
}

TEST(Adapters, MslsNpySplitByCityAndReindexed) {
  const fs::path root = test::TempDir();
  // Three Copenhagen database images at y = 0, 10, 100; queries at y = 5 (db 0, 1) and 100 (db 2).
  test::WriteMsls(root, "cph", {{0, 0}, {0, 10}, {0, 100}}, {{0, 5}, {0, 100}});
  const Dataset ds = LoadDataset(YAML::Node("msls_cph"), Ctx(root));
  // Keys are k3, k2, k1 (database) and q2, q1 (queries) in file order: natural order reverses both.
  EXPECT_EQ(ds.db_images, (std::vector<std::string>{"k1.jpg", "k2.jpg", "k3.jpg"}));
  EXPECT_EQ(ds.q_images, (std::vector<std::string>{"q1.jpg", "q2.jpg"}));
  // q1 (file query 1, at 100) -> file db 2 = k1 -> 0; q2 (file query 0) -> file db 0, 1 = k3, k2 -> 2, 1;
  // its cross-city positive is dropped.
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0}, {1, 2}}));
  EXPECT_EQ(ds.gt.rule, "msls-val-npy");
  // The San Francisco descriptor sees only the one SF query and the two SF database images.
  const Dataset sf = LoadDataset(YAML::Node("msls_sf"), Ctx(root));
  EXPECT_EQ(sf.db_images, (std::vector<std::string>{"o0.jpg", "o1.jpg"}));
  EXPECT_EQ(sf.q_images, (std::vector<std::string>{"oq.jpg"}));
  EXPECT_EQ(sf.gt.positives, (std::vector<P>{{0, 1}}));
}

TEST(Adapters, MslsOfficialCsv) {
  const fs::path root = test::TempDir();
  const test::Layout l = test::WriteMslsCsv(root, "sf", {{0, 0}, {0, 10}, {0, 100}}, {{0, 5}, {0, 100}});
  const Dataset ds = LoadDataset(Yaml("{name: msls_sf, ground_truth: {source: csv, city: sf}}"), Ctx(root));
  EXPECT_EQ(ds.db_images, l.db_images);
  EXPECT_EQ(ds.gt.positives, l.positives);
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0}, {1, 2}}));
  EXPECT_EQ(ds.gt.rule, "utm-radius");
}

TEST(Adapters, SeventeenPlacesWindowsAndVprBench) {
  const fs::path root = test::TempDir();
  test::Write17Places(root, 20, 15, true);
  const Dataset r15 = LoadDataset(YAML::Node("17places"), Ctx(root));
  EXPECT_EQ(r15.gt.positives[0].size(), 16u);  // 0..15
  EXPECT_EQ(r15.gt.positives[19].front(), 4);
  const Dataset r5 = LoadDataset(YAML::Node("17places_r5"), Ctx(root));
  EXPECT_EQ(r5.gt.positives[10], (P{5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}));
  EXPECT_EQ(r5.gt.radius_unit, "frames");
  const Dataset vb = LoadDataset(Yaml("{name: 17places, ground_truth: {source: vprbench}}"), Ctx(root));
  EXPECT_EQ(vb.gt.positives, r15.gt.positives);
  EXPECT_EQ(vb.gt.rule, "positives-list");
}

TEST(Adapters, VpairGroundTruthWindowAndDistractors) {
  const fs::path root = test::TempDir();
  test::WriteVpair(root, 4);
  const Dataset ds = LoadDataset(YAML::Node("vpair"), Ctx(root));
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0, 1}, {0, 1, 2}, {1, 2, 3}, {2, 3}}));
  EXPECT_EQ(ds.db_images.size(), 4u);  // no distractors by default
  const Dataset w = LoadDataset(Yaml("{name: vpair, ground_truth: {source: window, window: 3}}"), Ctx(root));
  EXPECT_EQ(w.gt.positives[0], (P{0, 1, 2, 3}));
  const Dataset d = LoadDataset(Yaml("{name: vpair, ground_truth: {distractors: true}}"), Ctx(root));
  EXPECT_EQ(d.db_images.size(), 6u);
  EXPECT_EQ(d.db_images[4], "d_0.png");
  EXPECT_EQ(d.gt.positives, ds.gt.positives);
}

TEST(Adapters, InsideOutPickles) {
  const fs::path root = test::TempDir();
  // 50 m radius: query 0 at (0, 0) sees db 0 (0 m) and db 1 (50 m, inclusive), not db 2 (51 m).
  test::WriteInsideOut(root, {{0, 0}, {30, 40}, {0, 51}}, {{0, 0}, {1000, 0}});
  const Dataset ds = LoadDataset(YAML::Node("insideout"), Ctx(root));
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0, 1}, {}}));
  EXPECT_EQ(ds.gt.radius, 50.0);
  // A coordinates pickle of the wrong length is reported with both counts.
  py::SavePickle(root / "InsideOut/gps_q_new.pkl", *py::Value::List({py::Value::Tuple({py::Value::Float(0),
                                                                                         py::Value::Float(0)})}));
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("insideout"), Ctx(root)), "gps_q_new.pkl has 1 coordinates for 2 query");
}

TEST(Adapters, RevisitopPickleAndMatProtocols) {
  const fs::path root = test::TempDir();
  const test::Layout l = test::WriteRevisitop(root, "roxford5k", 5, 3, true);
  const Dataset med = LoadDataset(YAML::Node("roxford5k"), Ctx(root));
  ExpectMatches(med, l);
  EXPECT_EQ(med.evaluation, "revisitop");
  EXPECT_EQ(med.gt.protocol, "medium");
  EXPECT_EQ(med.gt.labels.size(), 3u);
  EXPECT_EQ(med.gt.query_boxes[0], (std::array<double, 4>{10, 20, 110, 220}));
  // Names im_5..im_1 and query_3..query_1 in file order; query_1 (file query 2): easy file db 2 (im_3 ->
  // natural 2), hard file db 3 (im_2 -> 1), junk file db 4 (im_1 -> 0).
  EXPECT_EQ(med.q_images[0], "query_1.jpg");
  EXPECT_EQ(med.gt.positives[0], (P{1, 2}));
  EXPECT_EQ(med.gt.junk[0], (P{0}));
  const Dataset hard = LoadDataset(YAML::Node("roxford5k_hard"), Ctx(root));
  EXPECT_EQ(hard.gt.positives[0], (P{1}));
  EXPECT_EQ(hard.gt.junk[0], (P{0, 2}));
  const Dataset m = LoadDataset(Yaml("{name: roxford5k, ground_truth: {gnd: gnd_roxford5k.mat}}"), Ctx(root));
  EXPECT_EQ(m.gt.positives, med.gt.positives);
  EXPECT_EQ(m.gt.junk, med.gt.junk);
  EXPECT_EQ(m.gt.query_boxes, med.gt.query_boxes);
}

TEST(Adapters, RevisitopMatWrittenByScipy) {
  // gnd_scipy.mat (tests/data/datasets/README.md): imlist a10 a2 a1 b, qimlist q1 q0, 1-based labels.
  const fs::path root = test::TempDir();
  const std::string f = (test::DataDir() / "datasets" / "gnd_scipy.mat").string();
  const std::string d = "{name: rx, adapter: revisitop, root: " + root.string() + ", ground_truth: {gnd: " + f;
  const Dataset med = LoadDataset(Yaml(d + "}}"), Ctx(""));
  EXPECT_EQ(med.db_images, (std::vector<std::string>{"a1.jpg", "a2.jpg", "a10.jpg", "b.jpg"}));
  EXPECT_EQ(med.q_images, (std::vector<std::string>{"q0.jpg", "q1.jpg"}));
  // Natural q0 is file query 1: easy {}, hard {4 -> b -> 3}, junk {1 -> a10 -> 2}. Natural q1 is file query
  // 0: easy {1, 3 -> a10, a1 -> 2, 0}, hard {2 -> a2 -> 1}, no junk. Boxes follow their queries.
  EXPECT_EQ(med.gt.positives, (std::vector<P>{{3}, {0, 1, 2}}));
  EXPECT_EQ(med.gt.junk, (std::vector<P>{{2}, {}}));
  EXPECT_EQ(med.gt.query_boxes[1], (std::array<double, 4>{10.5, 20, 30, 40}));
  const Dataset hard = LoadDataset(Yaml(d + ", protocol: hard}}"), Ctx(""));
  EXPECT_EQ(hard.gt.positives, (std::vector<P>{{3}, {1}}));
  EXPECT_EQ(hard.gt.junk, (std::vector<P>{{2}, {0, 2}}));
}

TEST(Adapters, BaiduOoiObjects) {
  const fs::path root = test::TempDir();
  const test::Layout l = test::WriteBaiduOoi(root, 3, 4);
  const Dataset ds = LoadDataset(YAML::Node("baidu_ooi"), Ctx(root));
  ExpectMatches(ds, l);
  ASSERT_EQ(ds.objects.size(), 4u);
  EXPECT_EQ(ds.q_images[0], ds.q_images[2]);  // two objects in one image
  EXPECT_EQ(ds.objects[0].width, 320);
  EXPECT_EQ(ds.objects[0].shape, "box");
  // Box [100, 300) x [100, 260) at 640x480 -> SAM columns 50..149 (centres 2x + 1 in [100, 300)), rows 50..129.
  EXPECT_EQ(ds.objects[0].area(), 100 * 80);
  EXPECT_EQ(ds.objects[0].mask[50 * 320 + 50], 1);
  EXPECT_EQ(ds.objects[0].mask[49 * 320 + 50], 0);
  EXPECT_EQ(ds.objects[1].shape, "polygon");
  EXPECT_GT(ds.objects[1].area(), 0);
  EXPECT_EQ(ds.gt.rule, "ooi-annotations");
}

// The generic adapters: a new dataset with nothing but a YAML mapping.
class GenericAdapters : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir();
    test::TouchImages(dir_ / "db", {"a.jpg", "b.jpg", "c.jpg"});
    test::TouchImages(dir_ / "q", {"x.jpg", "y.jpg"});
  }
  Dataset Load(const std::string& adapter, const std::string& gt) {
    return LoadDataset(Yaml("{name: mine, adapter: " + adapter + ", root: " + dir_.string() +
                            ", db_images: db, q_images: q, ground_truth: " + gt + "}"),
                       Ctx(""));
  }
  fs::path dir_;
};

TEST_F(GenericAdapters, CoordinatesCsv) {
  WriteFileAtomic(dir_ / "db.csv", "name,x,y\na.jpg,0,0\nb,10,0\nc.jpg,30,0\n");  // b without its extension
  WriteFileAtomic(dir_ / "q.csv", "name,x,y\nx.jpg,5,0\ny.jpg,29,0\n");
  const Dataset ds = Load("coordinates", "{db_file: db.csv, q_file: q.csv, radius: 5}");
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0, 1}, {2}}));
  // One headerless 3-D file for both sides.
  WriteFileAtomic(dir_ / "all.csv", "a.jpg,0,0,0\nb.jpg,0,0,9\nc.jpg,3,4,1\nx.jpg,0,0,1\ny.jpg,50,0,0\n");
  const Dataset d3 = Load("coordinates", "{file: all.csv, radius: 5}");
  EXPECT_EQ(d3.gt.rule, "coordinates-3d-radius");
  EXPECT_EQ(d3.gt.positives, (std::vector<P>{{0, 2}, {}}));  // b is 8 away in z, c exactly 5
  WriteFileAtomic(dir_ / "q.csv", "name,x,y\nx.jpg,5,0\n");
  EXPECT_THROW_WITH(Load("coordinates", "{db_file: db.csv, q_file: q.csv, radius: 5}"), "q.csv",
                    "no row for 1 of 2 query images", "'y.jpg'");
  EXPECT_THROW_WITH(Load("coordinates", "{db_file: db.csv, q_file: q.csv}"), "radius is required");
}

TEST_F(GenericAdapters, PositivesListsInEveryFormat) {
  // Query x: {a, c}; query y: {} -- as indices, names, pairs and dicts.
  SaveNpy(dir_ / "p.npy", py::NdArray::FromObjects({2}, {py::Value::Array(py::NdArray::FromInt64s({2}, {2, 0})),
                                                         py::Value::Array(py::NdArray::FromInt64s({0}, {}))}));
  EXPECT_EQ(Load("positives", "{file: p.npy}").gt.positives, (std::vector<P>{{0, 2}, {}}));
  py::SavePickle(dir_ / "p.pkl", *py::Value::Dict({{py::Value::Str("x.jpg"), py::Value::List({py::Value::Str("a.jpg"),
                                                                                              py::Value::Str("c")})}}));
  EXPECT_EQ(Load("positives", "{file: p.pkl}").gt.positives, (std::vector<P>{{0, 2}, {}}));
  WriteFileAtomic(dir_ / "p.csv", "query,positive\nx.jpg,a.jpg\n0,2\n");
  EXPECT_EQ(Load("positives", "{file: p.csv}").gt.positives, (std::vector<P>{{0, 2}, {}}));
  WriteFileAtomic(dir_ / "p.txt", "1 3\n\n");
  EXPECT_EQ(Load("positives", "{file: p.txt, base: 1}").gt.positives, (std::vector<P>{{0, 2}, {}}));
  // VPR-Bench style pairs [query, refs] in a 2-D object array.
  SaveNpy(dir_ / "pairs.npy",
          py::NdArray::FromObjects({1, 2}, {py::Value::Int(1), py::Value::Array(py::NdArray::FromInt64s({1}, {1}))}));
  EXPECT_EQ(Load("positives", "{file: pairs.npy}").gt.positives, (std::vector<P>{{}, {1}}));
  WriteFileAtomic(dir_ / "bad.txt", "1 7\n\n");
  EXPECT_THROW_WITH(Load("positives", "{file: bad.txt}"), "bad.txt", "line 1", "database index 7",
                    "outside [0, 3)");
  WriteFileAtomic(dir_ / "short.txt", "1\n");
  EXPECT_THROW_WITH(Load("positives", "{file: short.txt}"), "1 lines for 2 queries");
}

TEST_F(GenericAdapters, FrameWindowAndIndexPairs) {
  EXPECT_EQ(Load("frame-window", "{window: 1}").gt.positives, (std::vector<P>{{0, 1}, {0, 1, 2}}));
  EXPECT_THROW_WITH(Load("index-pairs", "{}"), "as many database as query images", "3 and 2");
  test::TouchImages(dir_ / "q", {"z.jpg"});
  EXPECT_EQ(Load("index-pairs", "{}").gt.positives, (std::vector<P>{{0}, {1}, {2}}));
}

TEST_F(GenericAdapters, VgNamesGiveReadableErrors) {
  EXPECT_THROW_WITH(Load("vg", "{}"), "dataset mine database", "'a.jpg' is not a VG-style name");
}

}  // namespace
}  // namespace vpr

namespace vpr {
namespace {

TEST(AdapterVariants, PittsImageOrderFromNpyLists) {
  const fs::path root = test::TempDir();
  const std::vector<Pos> db = {{584210, 4477126}, {584220, 4477126}, {584300, 4477126}};
  const std::vector<Pos> q = {{584215, 4477146}, {584290, 4477126}};
  const test::Layout l = test::WritePitts30k(root, db, q, false);
  const Dataset a = LoadDataset(YAML::Node("pitts30k"), Ctx(root));
  // database.npy lists the database in reverse (with folders, as the reference's lists do); queries.npy as is.
  std::vector<std::string> rev;
  for (auto it = a.db_images.rbegin(); it != a.db_images.rend(); ++it) rev.push_back("database/" + *it);
  SaveNpy(l.root / "database.npy", py::NdArray::FromStrings({static_cast<int64_t>(rev.size())}, rev));
  SaveNpy(l.root / "queries.npy", py::NdArray::FromStrings({static_cast<int64_t>(a.q_images.size())}, a.q_images));
  const Dataset b = LoadDataset(Yaml("{name: pitts30k, ground_truth: {image_order: npy}}"), Ctx(root));
  EXPECT_EQ(b.db_images, (std::vector<std::string>(a.db_images.rbegin(), a.db_images.rend())));
  EXPECT_EQ(b.q_images, a.q_images);
  EXPECT_EQ(b.gt.positives, (std::vector<P>{{1, 2}, {0}}));  // a's {0, 1}, {2} in the reversed order
  EXPECT_THROW_WITH(LoadDataset(Yaml("{name: pitts30k, ground_truth: {image_order: npy, source: mat}}"), Ctx(root)),
                    "image_order: npy needs source: names");
}

TEST(AdapterVariants, InsideOutUsesAllGpsColumnsOrFailsClearly) {
  const fs::path root = test::TempDir();
  test::WriteInsideOut(root, {{0, 0}, {0, 0}, {30, 40}}, {{0, 0}});
  // Third column (altitude): db 2 is 50.01 m away in 3-D (a positive with the first two columns only).
  const fs::path dir = root / "InsideOut";
  py::SavePickle(dir / "gps_db_correct.pkl",
                 *py::Value::Array(py::NdArray::FromDoubles({3, 3}, {0, 0, 0, 0, 0, 40, 30, 40, 1})));
  py::SavePickle(dir / "gps_q_new.pkl", *py::Value::Array(py::NdArray::FromDoubles({1, 3}, {0, 0, 0})));
  const Dataset ds = LoadDataset(YAML::Node("insideout"), Ctx(root));
  EXPECT_EQ(ds.gt.positives, (std::vector<P>{{0, 1}}));
  EXPECT_THROW_WITH(LoadDataset(Yaml("{name: insideout, ground_truth: {gps_columns: 2}}"), Ctx(root)),
                    "gps_db_correct.pkl has 3 coordinate columns", "gps_columns: 2");
  py::SavePickle(dir / "gps_q_new.pkl", *py::Value::Array(py::NdArray::FromDoubles({1, 2}, {0, 0})));
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("insideout"), Ctx(root)), "has 3 coordinate columns but",
                    "gps_q_new.pkl has 2");
}

TEST(AdapterVariants, OoiObjectsWithoutPositivesAreReported) {
  const fs::path root = test::TempDir();
  test::WriteBaiduOoi(root, 3, 4);
  const fs::path file = root / "baidu" / "ooi_annotations.json";
  std::string js = ReadFile(file);
  // Object ooi-1 loses its positives.
  const size_t at = js.find("\"positives\": [", js.find("\"ooi-1\""));
  js.replace(at, js.find(']', at) - at + 1, "\"positives\": []");
  WriteFileAtomic(file, js);
  const Dataset ds = LoadDataset(YAML::Node("baidu_ooi"), Ctx(root));
  EXPECT_EQ(ds.q_images.size(), 4u);  // kept as a query
  EXPECT_EQ(ObjectsWithoutPositives(ds), (std::vector<std::string>{"ooi-1"}));
  EXPECT_NE(ds.gt.notes.find("1 objects without positives: ooi-1"), std::string::npos) << ds.gt.notes;
}

}  // namespace
}  // namespace vpr
