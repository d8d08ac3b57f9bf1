// `vprbench synth --variants` (synth/variants.h): the OOI annotations load through the ooi adapter with
// positives for every object, and the precomputed global descriptors match the dataset's image order.
#include "synth/variants.h"

#include <gtest/gtest.h>

#include <cmath>

#include "datasets/dataset.h"
#include "io/caches.h"
#include "io/global_descriptors.h"
#include "test_support.h"

namespace vpr::synth {
namespace {

TEST(SynthVariants, OoiAnnotationsAndGlobalDescriptorsLoad) {
  const fs::path out = test::TempDir();
  const SynthOptions o = SynthOptions::Preset("tiny");
  WriteSynthDataset(o, out);
  const World world = BuildWorld(o);
  const SynthVariantPaths v = WriteSynthVariantFiles(world, out);
  const DatasetContext ctx = MakeDatasetContext(out.string());
  const Dataset base = LoadDatasetFile(out / "dataset.yaml", ctx);
  const Dataset ooi = LoadDatasetFile(v.ooi_dataset_yaml, ctx);
  EXPECT_EQ(ooi.db_images, base.db_images);
  ASSERT_GE(ooi.objects.size(), 10u);  // tiny: 30 queries, most with a visible place object and positives
  EXPECT_TRUE(ObjectsWithoutPositives(ooi).empty());
  const MaskCache q_masks(out / "out" / "synthtiny_q_masks_112.h5");
  for (size_t i = 0; i < ooi.objects.size(); ++i) {
    EXPECT_TRUE(q_masks.Has(ooi.objects[i].image)) << ooi.objects[i].id;
    EXPECT_GT(ooi.objects[i].area(), 0);
  }
  const GlobalDescriptorFile g = ReadGlobalDescriptorFile(v.global_descriptors);
  EXPECT_EQ(g.method, "synth-gap");
  EXPECT_EQ(g.db.dim, o.dim);
  const GlobalDescriptors db = MatchToImageOrder(g.db, base.db_images, v.global_descriptors, "db");
  const GlobalDescriptors q = MatchToImageOrder(g.q, base.q_images, v.global_descriptors, "q");
  EXPECT_EQ(q.count(), static_cast<int64_t>(base.q_images.size()));
  for (int64_t i = 0; i < db.count(); ++i) {
    double n = 0;
    for (int d = 0; d < db.dim; ++d) n += db.row(i)[d] * db.row(i)[d];
    EXPECT_GT(n, 0.0);
    EXPECT_LE(n, 1.0 + 1e-6);  // a mean of unit vectors
  }
}

}  // namespace
}  // namespace vpr::synth
