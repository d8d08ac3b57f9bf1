// Real files from the SegVLAD release (../shared/reference-data, not part of the repository): every
// vocabulary c_centers.pt and every .npy image list / ground truth must load with the expected shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "io/npy.h"
#include "io/torch_pt.h"
#include "test_support.h"

namespace vpr {
namespace {

fs::path ReferenceDir() { return test::SharedDir() / "reference-data"; }

#define SKIP_WITHOUT_REFERENCE_DATA()                                                                     \
  if (!fs::is_directory(ReferenceDir()))                                                                  \
  GTEST_SKIP() << "reference data folder " << ReferenceDir() << " is absent (set VPRBENCH_SHARED to the " \
               << "folder holding reference-data/)"

std::vector<fs::path> FilesWithExtension(const std::string& ext) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(ReferenceDir()))
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ReferenceData, EveryVocabularyLoads) {
  SKIP_WITHOUT_REFERENCE_DATA();
  const std::vector<fs::path> files = FilesWithExtension(".pt");
  EXPECT_GE(files.size(), 35u);  // 34 c_centers.pt + urban/pitts_nv_c_centers.pt
  bool saw_newer_format = false;
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const TorchTensor t = LoadTorchTensor(f);
    EXPECT_EQ(t.dtype, "float32");
    ASSERT_EQ(t.shape.size(), 2u);
    EXPECT_EQ(t.shape[0], 32);
    EXPECT_TRUE(t.shape[1] == 1536 || t.shape[1] == 768) << t.shape[1];
    const bool finetuned = f.parent_path().filename().string().find("NVFinetuned") != std::string::npos ||
                           f.filename() == "pitts_nv_c_centers.pt";
    EXPECT_EQ(t.shape[1], finetuned ? 768 : 1536);
    double norm0 = 0;
    for (size_t i = 0; i < t.data.size(); ++i) {
      ASSERT_TRUE(std::isfinite(t.data[i])) << i;
      if (static_cast<int64_t>(i) < t.shape[1]) norm0 += double(t.data[i]) * t.data[i];
    }
    // SPEC 1.3: centres are not unit norm (about 0.4 to 1.0).
    EXPECT_GT(std::sqrt(norm0), 0.1);
    EXPECT_LT(std::sqrt(norm0), 1.5);
    if (f.filename() == "pitts_nv_c_centers.pt") saw_newer_format = true;
  }
  EXPECT_TRUE(saw_newer_format) << "urban/pitts_nv_c_centers.pt (byteorder member) not found";
}

TEST(ReferenceData, EveryNpyLoadsWithExpectedShapes) {
  SKIP_WITHOUT_REFERENCE_DATA();
  const std::map<std::string, std::pair<std::string, int64_t>> expected = {
      {"msls_val_qImages.npy", {"U", 747}},
      {"msls_val_qIdx.npy", {"i", 740}},
      {"msls_val_pIdx.npy", {"O", 740}},
      {"pitts30k_test_dbImages.npy", {"U", 10000}},
      {"pitts30k_test_qImages.npy", {"U", 6816}},
      {"baidu_dbImages.npy", {"U", 689}},
      {"baidu_dbgImages_gt.npy", {"U", 689}},
      {"baidu_qImages.npy", {"U", 2292}},
      {"baidu_qImages_gt.npy", {"U", 2292}},
      {"amstertime_dbImages.npy", {"U", 1231}},
      {"amstertime_qImages.npy", {"U", 1231}},
  };
  size_t checked = 0;
  for (const fs::path& f : FilesWithExtension(".npy")) {
    SCOPED_TRACE(f.string());
    const py::NdArray a = LoadNpy(f);
    const auto it = expected.find(f.filename().string());
    if (it == expected.end()) continue;  // loaded without error; no shape on record
    ++checked;
    EXPECT_EQ(a.shape, (std::vector<int64_t>{it->second.second}));
    const std::string kind = it->second.first;
    if (kind == "U") {
      const std::vector<std::string> s = a.ToStrings(f.string());
      EXPECT_EQ(static_cast<int64_t>(s.size()), it->second.second);
      EXPECT_FALSE(s.front().empty());
    } else if (kind == "i") {
      EXPECT_EQ(a.dtype, "<i8");
      const std::vector<int64_t> v = a.ToInt64s(f.string());
      EXPECT_GE(*std::min_element(v.begin(), v.end()), 0);
    } else {
      ASSERT_TRUE(a.is_object());
      for (const py::ValuePtr& o : a.objects) {
        const py::NdArray& pos = o->AsArray(f.string());
        EXPECT_EQ(pos.shape.size(), 1u);
        pos.ToInt64s(f.string());
      }
    }
  }
  EXPECT_EQ(checked, expected.size());
}

}  // namespace
}  // namespace vpr
