#include "io/inspect.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

const fs::path kInputs = test::SegvladDevDir() / "inputs";

TEST(Inspect, MasksCacheSummary) {
  const std::string s = InspectFile(kInputs / "synthdev/out/synthdev_r_masks_112.h5");
  EXPECT_NE(s.find("SAM masks cache"), std::string::npos) << s;
  EXPECT_NE(s.find("images:          40"), std::string::npos) << s;
  EXPECT_NE(s.find("533 in total; per image min 1 / mean 13.3 / max 22"), std::string::npos) << s;
  EXPECT_NE(s.find("84x112"), std::string::npos) << s;
}

TEST(Inspect, FeaturesCacheSummary) {
  InspectOptions o;
  o.full = true;
  const std::string s = InspectFile(kInputs / "synthdev/out/synthdev_q_dino_224.h5", o);
  EXPECT_NE(s.find("images:          30"), std::string::npos) << s;
  EXPECT_NE(s.find("D=64, h=12, w=16"), std::string::npos) << s;
  EXPECT_NE(s.find("L2-normalised"), std::string::npos) << s;
  EXPECT_NE(s.find("over 30 images"), std::string::npos) << s;
}

TEST(Inspect, VocabularyAndErrors) {
  const std::string s = InspectFile(kInputs / "cache/vocabulary/dinov2_vitg14/l31_value_c32/synthdev/c_centers.pt");
  EXPECT_NE(s.find("shape [32, 64]"), std::string::npos) << s;
  const fs::path bad = test::TempDir() / "bad.h5";
  WriteFileAtomic(bad, "not hdf5 at all");
  EXPECT_THROW_WITH(InspectFile(bad), "bad.h5", "not an HDF5 file");
  EXPECT_THROW_WITH(InspectFile(test::TempDir() / "absent.h5"), "absent.h5", "not found");
}

}  // namespace
}  // namespace vpr
