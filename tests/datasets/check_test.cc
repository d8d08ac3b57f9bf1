// `datasets check` and `datasets list`: what is reported for missing, incomplete and inconsistent data.
#include "datasets/check.h"

#include <gtest/gtest.h>

#include "io/caches.h"
#include "layouts.h"
#include "test_support.h"

namespace vpr {
namespace {

DatasetContext Ctx(const fs::path& data_root) {
  DatasetContext c;
  c.data_root = data_root;
  c.descriptors_dir = DefaultDescriptorsDir();
  return c;
}

bool Has(const CheckReport& r, Severity s, const std::string& text) {
  for (const auto& i : r.issues)
    if (i.severity == s && i.message.find(text) != std::string::npos) return true;
  return false;
}

// Masks and features of AmsterTime's layout (SAM and DINO at 256x256: grid 18x18).
void WriteCaches(const Dataset& ds, const std::vector<std::string>& skip_db, int grid = 18) {
  const CacheFiles& c = ds.Caches("dinov2_vitg14");
  const std::vector<uint8_t> mask(static_cast<size_t>(ds.sam_width) * ds.sam_height, 1);
  const std::vector<float> feat(static_cast<size_t>(grid) * grid * 1536, 0.5f);
  MaskCacheWriter dbm(c.db_masks), qm(c.q_masks);
  FeatureCacheWriter dbf(c.db_features), qf(c.q_features);
  for (const auto& im : ds.db_images) {
    if (std::find(skip_db.begin(), skip_db.end(), im) != skip_db.end()) continue;
    dbm.Add(im, ds.sam_height, ds.sam_width, mask);
    dbf.Add(im, grid, grid, 1536, feat.data());
  }
  for (const auto& im : ds.q_images) {
    qm.Add(im, ds.sam_height, ds.sam_width, mask);
    qf.Add(im, grid, grid, 1536, feat.data());
  }
}

TEST(Check, ReportsCountsAndMissingCaches) {
  const fs::path root = test::TempDir();
  test::WriteAmsterTime(root, 3);
  const CheckReport r = CheckDataset(YAML::Node("amstertime"), Ctx(root));
  EXPECT_TRUE(r.loaded);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(Has(r, Severity::kError, "database: 3 images, expected 1231 (SPEC section 3)")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kOk, "database image files: all 3 present")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kWarning, "backbone dinov2_vitg14: 4 of 4 cache files missing")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kError, "no backbone has all four cache files")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kWarning, "domain vocabulary")) << r.Text();
  // A named backbone must be complete.
  CheckOptions o;
  o.backbones = {"dinov2_vitb14_nv"};
  EXPECT_TRUE(Has(CheckDataset(YAML::Node("amstertime"), Ctx(root), o), Severity::kError,
                  "backbone dinov2_vitb14_nv: 4 of 4 cache files missing"));
}

TEST(Check, ReportsImagesMissingFromCachesAndBadShapes) {
  const fs::path root = test::TempDir();
  test::WriteAmsterTime(root, 3);
  const Dataset ds = LoadDataset(YAML::Node("amstertime"), Ctx(root));
  WriteCaches(ds, {"0001.png"});
  const CheckReport r = CheckLoadedDataset(ds, Ctx(root));
  EXPECT_TRUE(Has(r, Severity::kError, "AmsterTime_new_masks.h5: 1 of 3 database images are not in the cache ('0001.png')"))
      << r.Text();
  EXPECT_TRUE(Has(r, Severity::kError, "1 ground-truth positives (1 queries) are database images missing")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kOk, "AmsterTime_old_masks.h5: 3 images, masks 256x256")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kOk, "AmsterTime_q_dino_256.h5: 3 images, [1, 1536, 18, 18]")) << r.Text();

  // Features on the wrong grid (as if extracted at 224x224: 16x16) are named with the expected shape.
  const fs::path root2 = test::TempDir() / "b";
  test::WriteAmsterTime(root2, 2);
  const Dataset ds2 = LoadDataset(YAML::Node("amstertime"), Ctx(root2));
  WriteCaches(ds2, {}, 16);
  const CheckReport r2 = CheckLoadedDataset(ds2, Ctx(root2));
  EXPECT_TRUE(Has(r2, Severity::kError, "expected [1, 1536, 18, 18] (256x256 input / 14) but 1 images differ, e.g. "
                                        "'0000.png' is [1, 1536, 16, 16]"))
      << r2.Text();
  CheckOptions deep;
  deep.deep = true;
  EXPECT_TRUE(Has(CheckLoadedDataset(ds2, Ctx(root2), deep), Severity::kError, "but 2 images differ"));
}

TEST(Check, LoadFailuresSayWhatIsMissing) {
  const fs::path root = test::TempDir();
  test::WriteAmsterTime(root, 2);
  fs::remove_all(root / "AmsterTime/old");
  const CheckReport r = CheckDataset(YAML::Node("amstertime"), Ctx(root));
  EXPECT_FALSE(r.loaded);
  EXPECT_TRUE(Has(r, Severity::kError, "image folder")) << r.Text();
  EXPECT_TRUE(Has(r, Severity::kError, "AmsterTime/old does not exist")) << r.Text();
}

TEST(Check, ProbeForTheListCommand) {
  const fs::path root = test::TempDir();
  test::WriteAmsterTime(root, 2);
  const ProbeResult ok = ProbeDataset("amstertime", Ctx(root));
  EXPECT_TRUE(ok.found);
  EXPECT_EQ(ok.status, "ok");
  EXPECT_EQ(ok.num_db, 2u);
  EXPECT_TRUE(ok.backbones_complete.empty());
  const ProbeResult missing = ProbeDataset("pitts30k", Ctx(root));
  EXPECT_FALSE(missing.found);
  EXPECT_EQ(missing.status, "root " + (root / "pitts").string() + " not found");
  EXPECT_EQ(ProbeDataset("baidu", Ctx("")).status, "data root not set");
}

}  // namespace
}  // namespace vpr
