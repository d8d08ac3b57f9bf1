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

INSTANTIATE_TEST_SUITE_P(AllDatasets, LayoutEndToEnd, ::testing::ValuesIn(test::LayoutDatasets()),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return s;
                         });

}  // namespace
}  // namespace vpr
