// The real image lists and ground truths of the SegVLAD release in ../shared/reference-data (skipped when the
// folder is absent).
#include <gtest/gtest.h>

#include "datasets/dataset.h"
#include "datasets/image_lists.h"
#include "io/npy.h"
#include "test_support.h"

namespace vpr {
namespace {

fs::path Ref() { return test::SharedDir() / "reference-data" / "revisit-anything"; }

#define REQUIRE_REFERENCE_DATA()                                                                       \
  do {                                                                                                 \
    if (!fs::is_directory(Ref())) GTEST_SKIP() << "reference data folder " << Ref() << " is absent"; \
  } while (0)

DatasetContext Ctx() {
  DatasetContext c;
  c.descriptors_dir = DefaultDescriptorsDir();
  return c;
}

TEST(ReferenceData, PittsNameLists) {
  REQUIRE_REFERENCE_DATA();
  const fs::path d = Ref() / "VLAD-BuFF/datasets/Pittsburgh";
  const auto db = KeysOf(ReadNameList(d / "pitts30k_test_dbImages.npy", "db"), "db");
  const auto q = KeysOf(ReadNameList(d / "pitts30k_test_qImages.npy", "q"), "q");
  EXPECT_EQ(db.size(), 10000u);
  EXPECT_EQ(q.size(), 6816u);
  EXPECT_EQ(db[0], "000829_pitch1_yaw1.jpg");
  EXPECT_EQ(q[0], "000546_pitch1_yaw1.jpg");
  // The same lists as a descriptor's image lists (the names carry no UTM: only the lists are checked).
  const Dataset ds = LoadDataset(
      YAML::Load("{name: p, adapter: frame-window, root: " + d.string() +
                 ", db_images: pitts30k_test_dbImages.npy, q_images: pitts30k_test_qImages.npy, ground_truth: {window: 0}}"),
      Ctx());
  EXPECT_EQ(ds.db_images.size(), 10000u);
  EXPECT_EQ(ds.q_images.size(), 6816u);
}

TEST(ReferenceData, MslsQueriesPerCity) {
  REQUIRE_REFERENCE_DATA();
  const fs::path d = Ref() / "dataloaders/msls_npy_files";
  // The release lacks msls_val_dbImages.npy (18,871 paths). The positives of the Copenhagen queries index
  // 0..12555 and those of San Francisco 12556.., so a stand-in list with 12,556 Copenhagen then 6,315 San
  // Francisco database paths is consistent with them.
  const fs::path tmp = test::TempDir();
  std::vector<std::string> db;
  for (int i = 0; i < 12556; ++i) db.push_back("train_val/cph/database/images/c" + std::to_string(i) + ".jpg");
  for (int i = 0; i < 6315; ++i) db.push_back("train_val/sf/database/images/s" + std::to_string(i) + ".jpg");
  SaveNpy(tmp / "msls_val_dbImages.npy", py::NdArray::FromStrings({static_cast<int64_t>(db.size())}, db));
  size_t total = 0;
  for (const auto& [city, nq, ndb] : {std::tuple{"cph", 498u, 12556u}, std::tuple{"sf", 242u, 6315u}}) {
    const std::string y = std::string("{name: m, adapter: msls, root: ") + tmp.string() + ", ground_truth: {city: " +
                          city + ", npy_dir: " + d.string() + ", db_images_npy: " +
                          (tmp / "msls_val_dbImages.npy").string() + "}}";
    const Dataset ds = LoadDataset(YAML::Load(y), Ctx());
    EXPECT_EQ(ds.q_images.size(), nq) << city;
    EXPECT_EQ(ds.db_images.size(), ndb) << city;
    EXPECT_EQ(ds.gt.num_with_positives(), nq) << city;  // every query keeps a positive in its own city
    total += ds.gt.num_with_positives();
  }
  EXPECT_EQ(total, 740u);
}

TEST(ReferenceData, AmsterTimeVgNamesPairQueryIWithDatabaseI) {
  REQUIRE_REFERENCE_DATA();
  const fs::path d = Ref() / "VLAD-BuFF/datasets/amstertime";
  const Dataset ds = LoadDataset(YAML::Load("{name: a, adapter: vg, root: " + d.string() +
                                            ", db_images: amstertime_dbImages.npy, q_images: amstertime_qImages.npy, "
                                            "ground_truth: {radius: 25}}"),
                                 Ctx());
  ASSERT_EQ(ds.q_images.size(), 1231u);
  ASSERT_EQ(ds.db_images.size(), 1231u);
  for (size_t i = 0; i < ds.q_images.size(); ++i)
    ASSERT_EQ(ds.gt.positives[i], std::vector<int64_t>{static_cast<int64_t>(i)}) << "query " << i;
}

TEST(ReferenceData, BaiduLists) {
  REQUIRE_REFERENCE_DATA();
  const fs::path d = Ref() / "VLAD-BuFF/datasets/baidu";
  const auto db = KeysOf(ReadNameList(d / "baidu_dbImages.npy", "db"), "db");
  const auto q = KeysOf(ReadNameList(d / "baidu_qImages.npy", "q"), "q");
  EXPECT_EQ(db.size(), 689u);
  EXPECT_EQ(q.size(), 2292u);
  // Every image has its .camera file with the same stem (the pairing the baidu adapter uses).
  const auto dbgt = ReadNameList(d / "baidu_dbgImages_gt.npy", "db gt");
  const auto qgt = ReadNameList(d / "baidu_qImages_gt.npy", "q gt");
  ASSERT_EQ(dbgt.size(), db.size());
  ASSERT_EQ(qgt.size(), q.size());
  for (size_t i = 0; i < db.size(); ++i) EXPECT_EQ(Stem(dbgt[i]), Stem(db[i]));
  for (size_t i = 0; i < q.size(); ++i) EXPECT_EQ(Stem(qgt[i]), Stem(q[i]));
}

}  // namespace
}  // namespace vpr
