// Bad input gets a clear error naming the file, the image and the expected/actual values; a killed run
// resumes from its artefacts; results do not depend on the thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "experiment/pipeline.h"
#include "io/caches.h"
#include "io/hdf5.h"
#include "io/pickle.h"
#include "io/torch_pt.h"
#include "test_support.h"
#include "util/log.h"

namespace vpr {
namespace {

constexpr int kDim = 8, kSamW = 28, kSamH = 14, kImgW = 56, kImgH = 28;  // grid 2 x 4

struct Tiny {
  fs::path dir;
  Dataset ds;
  PipelineConfig cfg;
};

// Rectangular masks (S per image) and random unit features; query i sees database image i.
void WriteSplit(const fs::path& masks, const fs::path& feats, const std::vector<std::string>& names, uint32_t seed,
                int S = 5) {
  std::mt19937 rng(seed);
  MaskCacheWriter mw(masks);
  FeatureCacheWriter fw(feats);
  for (size_t i = 0; i < names.size(); ++i) {
    std::vector<uint8_t> bits(static_cast<size_t>(S) * kSamH * kSamW, 0);
    for (int s = 0; s < S; ++s) {
      const int r0 = rng() % 7, c0 = rng() % 14, r1 = r0 + 2 + rng() % 6, c1 = c0 + 2 + rng() % 13;
      for (int r = r0; r < r1; ++r)
        for (int c = c0; c < c1; ++c) bits[static_cast<size_t>(s) * kSamH * kSamW + r * kSamW + c] = 1;
    }
    mw.Add(names[i], kSamH, kSamW, bits);
    std::vector<float> f(2 * 4 * kDim);
    std::mt19937 frng(1000 + i);  // same features for db i and query i
    std::normal_distribution<float> n01;
    for (auto& v : f) v = n01(frng);
    fw.Add(names[i], 2, 4, kDim, f.data());
  }
}

Tiny MakeTiny(size_t n = 6) {
  Tiny t;
  t.dir = test::TempDir();
  std::vector<std::string> db, q;
  for (size_t i = 0; i < n; ++i) {
    db.push_back(fmt::format("db{:03d}.jpg", i));
    q.push_back(fmt::format("q{:03d}.jpg", i));
  }
  // Queries use the database names' features (same seed per index) under their own names.
  WriteSplit(t.dir / "db_masks.h5", t.dir / "db_dino.h5", db, 1);
  WriteSplit(t.dir / "q_masks.h5", t.dir / "q_dino.h5", q, 1);
  std::vector<float> centres(32 * kDim);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.4f, 0.4f);
  for (auto& c : centres) c = u(rng);
  SaveTorchTensor(t.dir / "c_centers.pt", {32, kDim}, centres, "c_centers");
  t.ds.name = "tiny";
  t.ds.root = t.dir;
  t.ds.db_images = db;
  t.ds.q_images = q;
  for (size_t i = 0; i < n; ++i) t.ds.gt.positives.push_back({static_cast<int64_t>(i)});
  t.ds.gt.junk.assign(n, {});
  t.ds.image_width = kImgW;
  t.ds.image_height = kImgH;
  t.ds.sam_width = kSamW;
  t.ds.sam_height = kSamH;
  CacheFiles& c = t.ds.caches["dinov2_vitg14"];
  c.db_masks = t.dir / "db_masks.h5";
  c.q_masks = t.dir / "q_masks.h5";
  c.db_features = t.dir / "db_dino.h5";
  c.q_features = t.dir / "q_dino.h5";
  t.cfg.vocabulary = (t.dir / "c_centers.pt").string();
  t.cfg.regions.order = 1;
  t.cfg.pca.fit.n_components = 4;
  return t;
}

RunOutput RunTiny(const Tiny& t, int threads = 1, const fs::path& work = {}) {
  RunOptions o;
  o.threads = threads;
  o.work_dir = work;
  return RunPipeline(t.ds, t.cfg, DatasetContext{}, o);
}

TEST(BadInput, MissingImageGroup) {
  Tiny t = MakeTiny();
  t.ds.db_images.push_back("db999.jpg");
  EXPECT_THROW_WITH(RunTiny(t), "db999.jpg", "missing from the masks cache", "db_masks.h5", "database");
}

TEST(BadInput, ImageInOneCacheOnly) {
  Tiny t = MakeTiny();
  // Rewrite the query masks with one image fewer: present in the features, absent from the masks.
  std::vector<std::string> q(t.ds.q_images.begin(), t.ds.q_images.end() - 1);
  WriteSplit(t.dir / "q_masks.h5", t.dir / "unused.h5", q, 1);
  EXPECT_THROW_WITH(RunTiny(t), "q005.jpg", "q_masks.h5", "is present in", "q_dino.h5");
}

TEST(BadInput, MaskSizeNotTheConfiguredSamSize) {
  Tiny t = MakeTiny();
  t.ds.sam_width = 40;
  EXPECT_THROW_WITH(RunTiny(t), "db000.jpg", "14x28", "14x40", "db_masks.h5");
}

TEST(BadInput, FeatureGridNotMatchingTheImageSize) {
  Tiny t = MakeTiny();
  t.ds.image_width = 70;  // grid 2 x 5 expected, the caches hold 2 x 4
  t.ds.sam_width = 35;
  WriteSplit(t.dir / "db_masks.h5", t.dir / "x.h5", t.ds.db_images, 1);
  {
    // masks at the new SAM size so that the first error is the feature grid
    std::vector<uint8_t> bits(35 * 14, 1);
    MaskCacheWriter mw(t.dir / "db_masks.h5");
    for (const auto& n : t.ds.db_images) mw.Add(n, 14, 35, bits);
  }
  EXPECT_THROW_WITH(RunTiny(t), "db000.jpg", "2x4", "2x5", "db_dino.h5");
}

TEST(BadInput, DimensionNotMatchingTheVocabulary) {
  Tiny t = MakeTiny();
  SaveTorchTensor(t.dir / "c_centers.pt", {32, 16}, std::vector<float>(32 * 16, 0.1f), "c_centers");
  EXPECT_THROW_WITH(RunTiny(t), "D=8", "D=16", "c_centers.pt");
}

TEST(BadInput, NonFiniteFeatures) {
  Tiny t = MakeTiny();
  {
    FeatureCacheWriter fw(t.dir / "q_dino.h5");
    for (size_t i = 0; i < t.ds.q_images.size(); ++i) {
      std::vector<float> f(2 * 4 * kDim, 0.5f);
      if (i == 2) f[3 * kDim + 5] = std::numeric_limits<float>::quiet_NaN();
      fw.Add(t.ds.q_images[i], 2, 4, kDim, f.data());
    }
  }
  EXPECT_THROW_WITH(RunTiny(t), "q002.jpg", "nan", "patch 3", "channel 5", "q_dino.h5");
}

TEST(BadInput, ImageWithZeroMasksIsAMissWithAWarning) {
  Tiny t = MakeTiny();
  {
    MaskCacheWriter mw(t.dir / "q_masks.h5");
    for (size_t i = 0; i < t.ds.q_images.size(); ++i) {
      std::vector<uint8_t> bits(i == 1 ? 0 : 3 * kSamH * kSamW, 1);
      mw.Add(t.ds.q_images[i], kSamH, kSamW, bits);
    }
  }
  const RunOutput out = RunTiny(t);
  EXPECT_TRUE(out.ranking.images[1].empty());
  EXPECT_EQ(out.recall.first_hit[1], -1);
  bool warned = false;
  for (const auto& w : out.result["warnings"]) warned |= w.get<std::string>().find("q001.jpg") != std::string::npos;
  EXPECT_TRUE(warned) << out.result["warnings"].dump();
}

TEST(BadInput, TruncatedOrNonHdf5Files) {
  Tiny t = MakeTiny();
  const std::string bytes = ReadFile(t.dir / "db_dino.h5");
  WriteFileAtomic(t.dir / "db_dino.h5", bytes.substr(0, bytes.size() / 3));
  EXPECT_THROW_WITH(RunTiny(t), "db_dino.h5");
  WriteFileAtomic(t.dir / "db_dino.h5", "this is not an HDF5 file");
  EXPECT_THROW_WITH(RunTiny(t), "db_dino.h5", "not an HDF5 file");
}

TEST(BadInput, PickleNamingAForbiddenGlobal) {
  Tiny t = MakeTiny();
  // A "PCA model" whose pickle would run os.system on load in Python.
  const std::string evil = std::string("\x80\x02") + "cos\nsystem\n" + "X\x02\x00\x00\x00id\x85R." ;
  WriteFileAtomic(t.dir / "evil.pkl", evil);
  t.cfg.pca.model = (t.dir / "evil.pkl").string();
  EXPECT_THROW_WITH(RunTiny(t), "os.system", "evil.pkl");
}

TEST(BadInput, EmptyMaskIsAnError) {
  Tiny t = MakeTiny();
  {
    MaskCacheWriter mw(t.dir / "db_masks.h5");
    for (size_t i = 0; i < t.ds.db_images.size(); ++i) {
      std::vector<uint8_t> bits(2 * kSamH * kSamW, 1);
      std::vector<MaskMeta> meta(2);
      meta[0].area = kSamH * kSamW;
      if (i == 3) std::fill(bits.begin() + kSamH * kSamW, bits.end(), 0);  // mask 1 of db003 is empty
      meta[1].area = i == 3 ? 0 : kSamH * kSamW;
      mw.Add(t.ds.db_images[i], kSamH, kSamW, bits, meta);
    }
  }
  t.cfg.regions.order = 0;
  EXPECT_THROW_WITH(RunTiny(t), "db003.jpg", "mask 1", "empty");
}

TEST(Determinism, SameNumbersAtAnyThreadCount) {
  const Tiny t = MakeTiny(9);
  const RunOutput a = RunTiny(t, 1), b = RunTiny(t, 3);
  EXPECT_EQ(a.db.data, b.db.data);
  EXPECT_EQ(a.q.data, b.q.data);
  EXPECT_EQ(a.matches.labels, b.matches.labels);
  EXPECT_EQ(a.matches.distances, b.matches.distances);
  EXPECT_EQ(a.ranking.images, b.ranking.images);
  EXPECT_EQ(a.result["recall"], b.result["recall"]);
}

TEST(Resume, ArtefactsAreReusedAndCorruptPartsRecomputed) {
  const Tiny t = MakeTiny(9);
  const fs::path work = t.dir / "work";
  const RunOutput first = RunTiny(t, 2, work);
  EXPECT_TRUE(first.result["time_s"].contains("pca_fit"));
  // A second run finds the PCA, the descriptors and the search results.
  const RunOutput second = RunTiny(t, 2, work);
  EXPECT_TRUE(second.result["time_s"].contains("search_reused"));
  EXPECT_TRUE(second.result["pca"]["reused"].get<bool>());
  EXPECT_EQ(first.db.data, second.db.data);
  EXPECT_EQ(first.result["recall"], second.result["recall"]);
  // A damaged descriptor part (e.g. a kill during a write of another tool) is ignored and recomputed.
  for (const auto& e : fs::recursive_directory_iterator(work))
    if (e.path().filename().string().rfind("q-", 0) == 0) WriteFileAtomic(e.path(), "garbage");
  const RunOutput third = RunTiny(t, 2, work);
  EXPECT_EQ(first.q.data, third.q.data);
  EXPECT_EQ(first.result["recall"], third.result["recall"]);
}

TEST(Resume, AResumedRunGivesTheFreshRunsDescriptors) {
  // Small parts, a "kill" after the first parts (later parts deleted), float32 PCA (whose products depend on
  // how rows are grouped): the resumed run must group images as the fresh one did.
  Tiny t = MakeTiny(11);
  t.cfg.pca.precision = PcaPrecision::kFloat32;
  const fs::path work = t.dir / "work";
  RunOptions o;
  o.threads = 2;
  o.work_dir = work;
  o.part_bytes = 64;
  const RunOutput fresh = RunPipeline(t.ds, t.cfg, DatasetContext{}, o);
  std::vector<fs::path> parts;
  for (const auto& e : fs::recursive_directory_iterator(work))
    if (e.path().filename().string().rfind("db-", 0) == 0) parts.push_back(e.path());
  std::sort(parts.begin(), parts.end());
  ASSERT_GE(parts.size(), 2u);
  for (size_t i = 1; i < parts.size(); ++i) fs::remove(parts[i]);
  for (const auto& e : fs::recursive_directory_iterator(work))
    if (e.path().filename().string().rfind("matches-", 0) == 0) fs::remove(e.path());
  const RunOutput resumed = RunPipeline(t.ds, t.cfg, DatasetContext{}, o);
  EXPECT_EQ(fresh.db.data, resumed.db.data);
  EXPECT_EQ(fresh.ranking.images, resumed.ranking.images);
}

}  // namespace
}  // namespace vpr
