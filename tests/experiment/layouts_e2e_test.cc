// Every dataset descriptor runs end to end: a tiny synthetic dataset is written in each dataset's published
// layout (tests/datasets/layouts.h), random caches in the original HDF5 layout are written at the
// descriptor's cache paths, and `vprbench run`'s pipeline is run on it by name with a data root.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "datasets/dataset.h"
#include "experiment/pipeline.h"
#include "io/caches.h"
#include "io/torch_pt.h"
#include "layouts.h"
#include "test_support.h"

namespace vpr {
namespace {

constexpr int kDim = 8;

// A few rectangles per image (at the dataset's SAM size) and random unit features on its grid.
void WriteCaches(const Dataset& ds, const std::vector<std::string>& names, const fs::path& masks_path,
                 const fs::path& features_path, uint32_t seed) {
  std::mt19937 rng(seed);
  MaskCacheWriter mw(masks_path);
  FeatureCacheWriter fw(features_path);
  const int H = ds.sam_height, W = ds.sam_width, gh = ds.image_height / 14, gw = ds.image_width / 14;
  std::set<std::string> done;
  for (const auto& name : names) {
    if (!done.insert(name).second) continue;  // object queries repeat their image
    const int S = 5;
    std::vector<uint8_t> bits(static_cast<size_t>(S) * H * W, 0);
    for (int s = 0; s < S; ++s) {
      const int r0 = rng() % (H / 2), c0 = rng() % (W / 2), r1 = r0 + 1 + rng() % (H / 2), c1 = c0 + 1 + rng() % (W / 2);
      for (int r = r0; r < r1; ++r)
        for (int c = c0; c < c1; ++c) bits[static_cast<size_t>(s) * H * W + r * W + c] = 1;
    }
    mw.Add(name, H, W, bits);
    std::vector<float> f(static_cast<size_t>(gh) * gw * kDim);
    std::normal_distribution<float> n01;  // test data only
    for (auto& v : f) v = n01(rng);
    fw.Add(name, gh, gw, kDim, f.data());
  }
}

class LayoutEndToEnd : public ::testing::TestWithParam<std::string> {};

TEST_P(LayoutEndToEnd, RunsByNameWithADataRoot) {
  const std::string name = GetParam();
  const fs::path root = test::TempDir();
  const test::Layout layout = test::WriteLayout(name, root, 4, 4);
  const DatasetContext ctx = MakeDatasetContext(root, DefaultDescriptorsDir(), root / "vocab");
  const Dataset ds = LoadDataset(YAML::Node(name), ctx);
  ASSERT_EQ(ds.db_images, layout.db_images);
  ASSERT_EQ(ds.q_images, layout.q_images);
  const CacheFiles& files = ds.Caches("dinov2_vitg14");
  WriteCaches(ds, ds.db_images, files.db_masks, files.db_features, 1);
  WriteCaches(ds, ds.q_images, files.q_masks, files.q_features, 2);
  PipelineConfig cfg;
  cfg.vocabulary = ds.domain_vocabulary.empty() ? "map" : "domain";
  const fs::path vocab = ResolveVocabulary(ds, cfg.vocabulary, cfg.backbone, ctx);
  std::vector<float> centres(32 * kDim);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (auto& c : centres) c = u(rng);
  SaveTorchTensor(vocab, {32, kDim}, centres, "c_centers");
  cfg.regions.order = 1;
  cfg.pca.enabled = false;
  const RunOutput out = RunPipeline(ds, cfg, ctx, RunOptions{});
  EXPECT_EQ(out.db.images(), static_cast<int64_t>(layout.db_images.size()));
  EXPECT_EQ(out.q.images(), static_cast<int64_t>(layout.q_images.size()));
  EXPECT_EQ(out.db.segments(), 5 * static_cast<int64_t>(std::set<std::string>(ds.db_images.begin(), ds.db_images.end()).size()));
  EXPECT_EQ(out.result["dataset"]["name"], ds.name);
  EXPECT_EQ(out.result["dataset"]["ground_truth"]["rule"], ds.gt.rule);
  EXPECT_EQ(out.recall.denominator, ds.queries_without_positives == "all"
                                         ? static_cast<int64_t>(ds.q_images.size())
                                         : static_cast<int64_t>(ds.gt.num_with_positives()));
  if (ds.evaluation == "revisitop") {
    EXPECT_TRUE(out.result.contains("map"));
  }
}

// regions.query_crop on ROxford's layout: the layout's gnd gives every query the box x 10..110, y 20..220; the
// query images are 1000x800 JPEG headers, so on the 320x240 masks the box keeps columns 3..34 and rows 6..65
// (pixel centres inside the box). Query masks that miss that window are dropped, the others clipped to it.
TEST(QueryCrop, ROxfordLayoutEndToEnd) {
  const fs::path root = test::TempDir();
  const test::Layout layout = test::WriteLayout("roxford5k", root, 4, 4);
  const DatasetContext ctx = MakeDatasetContext(root, DefaultDescriptorsDir(), root / "vocab");
  const Dataset ds = LoadDataset(YAML::Node("roxford5k"), ctx);
  const CacheFiles& files = ds.Caches("dinov2_vitg14");
  WriteCaches(ds, ds.db_images, files.db_masks, files.db_features, 1);
  WriteCaches(ds, ds.q_images, files.q_masks, files.q_features, 2);
  for (const auto& q : ds.q_images) test::WriteJpegHeader(ds.q_dir / q, 1000, 800);
  PipelineConfig cfg;
  cfg.vocabulary = "map";
  std::vector<float> centres(32 * kDim);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (auto& c : centres) c = u(rng);
  SaveTorchTensor(ResolveVocabulary(ds, cfg.vocabulary, cfg.backbone, ctx), {32, kDim}, centres, "c_centers");
  cfg.regions.order = 0;
  cfg.pca.enabled = false;
  cfg.regions.query_crop = true;
  // Expected per query: the masks with a pixel in the window.
  const MaskCache qm(files.q_masks);
  std::vector<int64_t> expected{0};
  for (const auto& q : ds.q_images) {
    const ImageMasks m = qm.Read(q);
    int64_t kept = 0;
    for (size_t s = 0; s < m.count(); ++s) {
      bool any = false;
      for (int r = 6; r <= 65 && !any; ++r)
        for (int c = 3; c <= 34 && !any; ++c) any = m.mask(s)[r * m.width + c] != 0;
      kept += any;
    }
    expected.push_back(expected.back() + kept);
  }
  const RunOutput out = RunPipeline(ds, cfg, ctx, RunOptions{});
  EXPECT_EQ(out.q.offsets, expected);
  EXPECT_LT(out.q.segments(), 5 * static_cast<int64_t>(ds.q_images.size()));  // the random masks do not all fit
  EXPECT_EQ(out.db.segments(), 5 * static_cast<int64_t>(ds.db_images.size()));  // database side untouched
  EXPECT_NE(out.result["config"].get<std::string>().find("regions=sam:crop|"), std::string::npos);
  EXPECT_EQ(out.result["options"]["regions"]["query_crop"], true);
  // A query image that is not there is a named error.
  const std::string gone = (ds.q_dir / ds.q_images[1]).string();
  fs::remove(gone);
  EXPECT_THROW_WITH(RunPipeline(ds, cfg, ctx, RunOptions{}), "regions.query_crop", "query 1", gone.c_str(),
                    "does not exist");
  // Datasets without query boxes refuse the option.
  const test::Layout a = test::WriteLayout("amstertime", root, 4, 4);
  const Dataset am = LoadDataset(YAML::Node("amstertime"), ctx);
  WriteCaches(am, am.db_images, am.Caches("dinov2_vitg14").db_masks, am.Caches("dinov2_vitg14").db_features, 1);
  WriteCaches(am, am.q_images, am.Caches("dinov2_vitg14").q_masks, am.Caches("dinov2_vitg14").q_features, 2);
  cfg.vocabulary = am.domain_vocabulary.empty() ? "map" : "domain";
  SaveTorchTensor(ResolveVocabulary(am, cfg.vocabulary, cfg.backbone, ctx), {32, kDim}, centres, "c_centers");
  EXPECT_THROW_WITH(RunPipeline(am, cfg, ctx, RunOptions{}), "regions.query_crop", "0 query boxes");
}

INSTANTIATE_TEST_SUITE_P(AllDatasets, LayoutEndToEnd, ::testing::ValuesIn(test::LayoutDatasets()),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return s;
                         });

}  // namespace
}  // namespace vpr
