// `vprbench synth` output: the files read back through the cache readers with the documented shapes, the
// ground truth follows the 25 m rule of the names, the edge cases are present, everything is a function of
// the seed, and the tiny world is a problem on which segment retrieval beats whole-image retrieval.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <nlohmann/json.hpp>

#include "io/caches.h"
#include "io/torch_pt.h"
#include "synth/kmeans.h"
#include "synth/masks.h"
#include "synth/synth.h"
#include "test_support.h"
#include "util/natsort.h"

namespace vpr::synth {
namespace {

using json = nlohmann::json;

json ReadJson(const fs::path& p) { return json::parse(ReadFile(p)); }

// Generated once per test process: tiny with its default seed, on 3 threads.
class SynthTiny : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("vprbench-synth-" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    SynthOptions o = SynthOptions::Preset("tiny");
    o.threads = 3;
    summary_ = new SynthSummary(WriteSynthDataset(o, *root_ / "a"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
    delete summary_;
  }
  static fs::path Dir(const char* which = "a") { return *root_ / which; }
  static const SynthPaths& Paths() { return summary_->paths; }
  static fs::path* root_;
  static SynthSummary* summary_;
};
fs::path* SynthTiny::root_ = nullptr;
SynthSummary* SynthTiny::summary_ = nullptr;

TEST_F(SynthTiny, WritesTheSegvladLayout) {
  const fs::path d = Dir();
  for (const char* f : {"out/synthtiny_r_masks_112.h5", "out/synthtiny_q_masks_112.h5", "out/synthtiny_r_dino_224.h5",
                        "out/synthtiny_q_dino_224.h5", "cache/vocabulary/dinov2_vitg14/l31_value_c32/synthtiny/c_centers.pt",
                        "gt.json", "world.json", "dataset.yaml"})
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  for (const auto& e : fs::recursive_directory_iterator(d))
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
  EXPECT_EQ(Paths().db_masks, d / "out/synthtiny_r_masks_112.h5");
}

TEST_F(SynthTiny, MasksReadBackNonEmptyWithSamMeta) {
  const json gt = ReadJson(Dir() / "gt.json");
  const json world = ReadJson(Dir() / "world.json");
  std::map<std::string, size_t> count;
  for (const auto& im : world["images"]) count[im["name"]] = im["masks"];
  size_t total = 0;
  for (const auto& [path, key] : {std::pair{Paths().db_masks, "db_names"}, std::pair{Paths().q_masks, "q_names"}}) {
    const MaskCache cache(path);
    const std::vector<std::string> names = cache.ImageNames();
    EXPECT_EQ(names, gt[key].get<std::vector<std::string>>());
    for (const auto& n : names) {
      const ImageMasks m = cache.Read(n, /*with_meta=*/true, 84, 112);
      ASSERT_GE(m.count(), 1u) << n;
      EXPECT_EQ(m.count(), count.at(n)) << n;
      total += m.count();
      for (size_t s = 0; s < m.count(); ++s) {
        int64_t area = 0;
        for (int p = 0; p < 84 * 112; ++p) area += m.mask(s)[p];
        EXPECT_GT(area, 0) << n << " mask " << s;
        EXPECT_EQ(m.meta[s].area, area) << n << " mask " << s;
        EXPECT_EQ(m.meta[s].crop_box, (std::array<double, 4>{0, 0, 112, 84}));
        EXPECT_GE(m.meta[s].predicted_iou, 0.88);
        EXPECT_GE(m.meta[s].stability_score, 0.92);
        const int px = int(m.meta[s].point_coords[0]), py = int(m.meta[s].point_coords[1]);
        EXPECT_TRUE(m.mask(s)[py * 112 + px]) << "point_coords must lie inside mask " << s << " of " << n;
      }
    }
  }
  EXPECT_EQ(total, summary_->db_masks + summary_->q_masks);
  // About 13 masks per image, like the fixture (13.1).
  EXPECT_GT(summary_->mean_masks, 10.0);
  EXPECT_LT(summary_->mean_masks, 16.0);
}

TEST_F(SynthTiny, FeaturesAreUnitNormWithClearLabels) {
  const TorchTensor voc = LoadTorchTensor(Paths().vocabulary);
  for (const auto& path : {Paths().db_features, Paths().q_features}) {
    const FeatureCache cache(path);
    for (const auto& n : cache.ImageNames()) {
      EXPECT_EQ(cache.Shape(n), (std::array<int64_t, 3>{64, 12, 16}));
      const FeatureGrid g = cache.Read(n, 12, 16, 64);  // throws on NaN / Inf
      for (int p = 0; p < 192; ++p) {
        double n2 = 0;
        for (int d = 0; d < 64; ++d) n2 += double(g.patch(p)[d]) * g.patch(p)[d];
        ASSERT_NEAR(std::sqrt(n2), 1.0, 1e-5) << n << " patch " << p;
      }
      // The label-margin redraw: best and second-best cosine to the centres differ by >= 5e-4.
      std::vector<float> margin;
      CosineAssign(g.data.data(), 192, 64, voc.data.data(), 32, 1, &margin);
      EXPECT_GE(*std::min_element(margin.begin(), margin.end()), 4.9e-4f) << n;
    }
  }
}

TEST_F(SynthTiny, VocabularyIsATorchTensorWithRealisticNorms) {
  const TorchTensor voc = LoadTorchTensor(Paths().vocabulary);
  EXPECT_EQ(voc.shape, (std::vector<int64_t>{32, 64}));
  EXPECT_EQ(voc.dtype, "float32");
  for (int c = 0; c < 32; ++c) {
    double n2 = 0;
    for (int d = 0; d < 64; ++d) n2 += double(voc.data[c * 64 + d]) * voc.data[c * 64 + d];
    EXPECT_GE(std::sqrt(n2), 0.3) << "centre " << c;
    EXPECT_LE(std::sqrt(n2), 1.1) << "centre " << c;
  }
  EXPECT_LT(summary_->vocab_norm_min, 0.999f);  // cluster means, not unit vectors
}

TEST_F(SynthTiny, GroundTruthFollowsTheNamesAndTheRadius) {
  const json gt = ReadJson(Dir() / "gt.json");
  const auto db = gt["db_names"].get<std::vector<std::string>>();
  const auto qs = gt["q_names"].get<std::vector<std::string>>();
  ASSERT_EQ(db.size(), 40u);
  ASSERT_EQ(qs.size(), 30u);
  auto sorted = db;
  NaturalSort(sorted);
  EXPECT_EQ(sorted, db);
  auto utm = [](const std::string& n) {  // '@east@north@name@rNNN@.jpg'
    const size_t a = n.find('@', 1);
    return std::pair{std::stod(n.substr(1, a - 1)), std::stod(n.substr(a + 1, n.find('@', a + 1) - a - 1))};
  };
  size_t without = 0;
  for (size_t q = 0; q < qs.size(); ++q) {
    EXPECT_NE(qs[q].find("@synthtiny@q"), std::string::npos);
    std::vector<int64_t> expect;
    const auto [qe, qn] = utm(qs[q]);
    for (size_t d = 0; d < db.size(); ++d) {
      const auto [de, dn] = utm(db[d]);
      const double dist = std::hypot(qe - de, qn - dn);
      if (dist <= 25.0) expect.push_back(static_cast<int64_t>(d));
      EXPECT_GT(std::abs(dist - 25.0), 0.04) << "borderline pair " << qs[q] << " " << db[d];
    }
    EXPECT_EQ(gt["positives"][q].get<std::vector<int64_t>>(), expect) << qs[q];
    without += expect.empty();
    // A query overlaps the two database windows it lies between (or none, for the absent place).
    EXPECT_TRUE(expect.empty() || expect.size() == 2) << qs[q];
  }
  EXPECT_EQ(without, 1u);
  EXPECT_EQ(summary_->queries_without_positives, 1u);
}

TEST_F(SynthTiny, EdgeCaseImagesArePresent) {
  const json world = ReadJson(Dir() / "world.json");
  std::map<std::string, int> kinds;
  for (const auto& e : world["edge_cases"]) {
    const std::string kind = e["kind"], split = e["split"], name = e["name"];
    ++kinds[split + ":" + kind];
    const MaskCache cache(split == "r" ? Paths().db_masks : Paths().q_masks);
    const ImageMasks m = cache.Read(name);
    const std::map<std::string, size_t> expected = {{"m1", 1}, {"m2", 2}, {"m3", 3}, {"m4", 4}};
    if (expected.count(kind)) {
      EXPECT_EQ(m.count(), expected.at(kind)) << name;
    }
    if (kind == "m1") {
      EXPECT_TRUE(std::all_of(m.bits.begin(), m.bits.end(), [](uint8_t b) { return b == 1; }));
    }
    if (kind == "dupc") {
      const auto pair = e["pair"].get<std::array<int, 2>>();
      const auto c = MaskCentroids(m.bits.data(), m.count(), m.height, m.width);
      ASSERT_GE(pair[0], 0);
      ASSERT_GE(pair[1], 0);
      ASSERT_NE(pair[0], pair[1]);
      EXPECT_EQ(c[pair[0]][0], c[pair[1]][0]) << name;  // bitwise identical
      EXPECT_EQ(c[pair[0]][1], c[pair[1]][1]) << name;
      // ... and no other pair of masks shares a centroid.
      for (size_t a = 0; a < c.size(); ++a)
        for (size_t b = a + 1; b < c.size(); ++b)
          if (int(a) != std::min(pair[0], pair[1]) || int(b) != std::max(pair[0], pair[1])) {
            EXPECT_NE(c[a], c[b]);
          }
    }
    if (kind == "nogt") {
      EXPECT_EQ(split, "q");
    }
  }
  for (const char* k : {"r:m1", "r:m2", "r:m3", "r:m4", "r:dupc", "q:m1", "q:m2", "q:m3", "q:m4", "q:dupc", "q:nogt"})
    EXPECT_EQ(kinds[k], 1) << k;
  EXPECT_EQ(kinds.count("r:collinear") + kinds.count("q:collinear"), 0u);
}

TEST_F(SynthTiny, DatasetYamlDescribesTheFiles) {
  const YAML::Node y = YAML::LoadFile((Dir() / "dataset.yaml").string());
  EXPECT_EQ(y["name"].as<std::string>(), "synthtiny");
  EXPECT_EQ(y["adapter"].as<std::string>(), "vg");
  EXPECT_EQ(y["root"].as<std::string>(), ".");
  EXPECT_EQ(y["db_images"].as<std::string>(), "cache");
  EXPECT_EQ(y["image_size"].as<std::vector<int>>(), (std::vector<int>{224, 168}));
  EXPECT_EQ(y["sam_size"].as<std::vector<int>>(), (std::vector<int>{112, 84}));
  EXPECT_EQ(y["ground_truth"]["radius"].as<double>(), 25.0);
  EXPECT_EQ(y["expected_counts"]["db"].as<int>(), 40);
  EXPECT_EQ(y["expected_counts"]["query"].as<int>(), 30);
  const YAML::Node c = y["caches"]["dinov2_vitg14"];
  for (const char* k : {"db_masks", "q_masks", "db_features", "q_features"})
    EXPECT_TRUE(fs::is_regular_file(Dir() / c[k].as<std::string>())) << k;
  EXPECT_TRUE(fs::is_regular_file(Dir() / y["vocabulary"]["domain"].as<std::string>()));
  EXPECT_EQ(y["vocabulary"]["map"].as<std::string>(), y["vocabulary"]["domain"].as<std::string>());
}

TEST_F(SynthTiny, SameSeedSameBytesAtAnyThreadCount) {
  SynthOptions o = SynthOptions::Preset("tiny");
  o.threads = 1;
  WriteSynthDataset(o, Dir("b"));
  for (const char* f : {"gt.json", "dataset.yaml", "world.json"})
    EXPECT_EQ(ReadFile(Dir("a") / f), ReadFile(Dir("b") / f)) << f;
  const SynthPaths pb = SynthLayout(SynthOptions::Preset("tiny"), Dir("b"));
  for (const auto& [pa_, pb_] : {std::pair{Paths().db_masks, pb.db_masks}, std::pair{Paths().q_masks, pb.q_masks}}) {
    const MaskCache a(pa_), b(pb_);
    for (const auto& n : a.ImageNames()) {
      const ImageMasks ma = a.Read(n, true), mb = b.Read(n, true);
      EXPECT_EQ(ma.keys, mb.keys) << n;
      EXPECT_EQ(ma.bits, mb.bits) << n;
      for (size_t s = 0; s < ma.count(); ++s) EXPECT_EQ(ma.meta[s].predicted_iou, mb.meta[s].predicted_iou);
    }
  }
  for (const auto& [pa_, pb_] : {std::pair{Paths().db_features, pb.db_features}, std::pair{Paths().q_features, pb.q_features}}) {
    const FeatureCache a(pa_), b(pb_);
    for (const auto& n : a.ImageNames()) EXPECT_EQ(a.Read(n).data, b.Read(n).data) << n;
  }
  EXPECT_EQ(LoadTorchTensor(Paths().vocabulary).data, LoadTorchTensor(pb.vocabulary).data);
}

TEST_F(SynthTiny, AnotherSeedAnotherWorld) {
  SynthOptions o = SynthOptions::Preset("tiny");
  o.seed += 1;
  const SynthSummary s = WriteSynthDataset(o, *root_ / "c");
  EXPECT_NE(ReadFile(Dir("a") / "gt.json"), ReadFile(*root_ / "c" / "gt.json"));
  const FeatureCache a(Paths().db_features), c(s.paths.db_features);
  EXPECT_NE(a.Read(a.ImageNames()[0]).data, c.Read(c.ImageNames()[0]).data);
  EXPECT_NE(LoadTorchTensor(Paths().vocabulary).data, LoadTorchTensor(s.paths.vocabulary).data);
}

// ---- an independent little evaluator: hard VLAD (SPEC 2 steps 5-6), order 0, weighted Borda (step 9) ----

using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Descriptors {
  Mat global, segments;        // rows L2-normalised, 32 * 64 columns
  std::vector<int> seg_image;  // segment -> image index
};

Descriptors Describe(const fs::path& masks, const fs::path& features, const TorchTensor& voc) {
  const int C = 32, D = 64, h = 12, w = 16, H = 168, W = 224, hs = 84, ws = 112;
  const MaskCache mc(masks);
  const FeatureCache fc(features);
  const auto names = mc.ImageNames();
  Descriptors out;
  std::vector<std::vector<double>> seg_rows, glob_rows;
  auto vlad = [&](const FeatureGrid& g, const std::vector<int>& labels, const std::vector<char>& in) {
    std::vector<double> v(C * D, 0.0);
    for (int p = 0; p < h * w; ++p)
      if (in[p])
        for (int d = 0; d < D; ++d) v[labels[p] * D + d] += double(g.patch(p)[d]) - voc.data[labels[p] * D + d];
    double total = 0;
    for (int k = 0; k < C; ++k) {
      double n2 = 0;
      for (int d = 0; d < D; ++d) n2 += v[k * D + d] * v[k * D + d];
      const double n = std::max(std::sqrt(n2), 1e-12);
      for (int d = 0; d < D; ++d) v[k * D + d] /= n;
    }
    for (double x : v) total += x * x;
    for (double& x : v) x /= std::max(std::sqrt(total), 1e-12);
    return v;
  };
  for (size_t i = 0; i < names.size(); ++i) {
    const FeatureGrid g = fc.Read(names[i]);
    const std::vector<int> labels = CosineAssign(g.data.data(), h * w, D, voc.data.data(), C, 1);
    glob_rows.push_back(vlad(g, labels, std::vector<char>(h * w, 1)));
    const ImageMasks m = mc.Read(names[i]);
    for (size_t s = 0; s < m.count(); ++s) {
      std::vector<char> in(h * w, 0);  // nearest upsampling to the image, then any pixel marks its patch
      for (int r = 0; r < H; ++r)
        for (int c = 0; c < W; ++c)
          if (m.mask(s)[(r * hs / H) * ws + c * ws / W]) in[std::min(r / 14, h - 1) * w + std::min(c / 14, w - 1)] = 1;
      seg_rows.push_back(vlad(g, labels, in));
      out.seg_image.push_back(static_cast<int>(i));
    }
  }
  auto to_mat = [](const std::vector<std::vector<double>>& rows) {
    Mat m(rows.size(), rows[0].size());
    for (size_t r = 0; r < rows.size(); ++r) m.row(r) = Eigen::Map<const Eigen::RowVectorXd>(rows[r].data(), rows[r].size());
    return m;
  };
  out.global = to_mat(glob_rows);
  out.segments = to_mat(seg_rows);
  return out;
}

TEST_F(SynthTiny, SegmentRetrievalBeatsWholeImageRetrieval) {
  const TorchTensor voc = LoadTorchTensor(Paths().vocabulary);
  const Descriptors db = Describe(Paths().db_masks, Paths().db_features, voc);
  const Descriptors q = Describe(Paths().q_masks, Paths().q_features, voc);
  const json gt = ReadJson(Dir() / "gt.json");
  const size_t nq = q.global.rows(), ndb = db.global.rows();
  auto positive = [&](size_t qi, int64_t d) {
    const auto p = gt["positives"][qi].get<std::vector<int64_t>>();
    return std::find(p.begin(), p.end(), d) != p.end();
  };
  // Whole image: nearest database VLAD.
  const Mat gs = q.global * db.global.transpose();
  // Segments: top-50 database segments per query segment, similarity 2 - |a - b|^2 = 2 cos, min-max
  // normalised over the whole block, summed per database image.
  const Mat ss = 2.0 * (q.segments * db.segments.transpose());
  const int K = 50;
  std::vector<std::vector<std::pair<double, int>>> top(ss.rows());
  double lo = 1e300, hi = -1e300;
  for (Eigen::Index s = 0; s < ss.rows(); ++s) {
    std::vector<int> idx(ss.cols());
    std::iota(idx.begin(), idx.end(), 0);
    std::partial_sort(idx.begin(), idx.begin() + K, idx.end(), [&](int a, int b) {
      return ss(s, a) > ss(s, b) || (ss(s, a) == ss(s, b) && a < b);
    });
    for (int k = 0; k < K; ++k) {
      top[s].push_back({ss(s, idx[k]), idx[k]});
      lo = std::min(lo, ss(s, idx[k]));
      hi = std::max(hi, ss(s, idx[k]));
    }
  }
  int hits_global = 0, hits_seg = 0, with_pos = 0;
  for (size_t i = 0; i < nq; ++i) {
    if (gt["positives"][i].empty()) continue;
    ++with_pos;
    Eigen::Index best;
    gs.row(i).maxCoeff(&best);
    hits_global += positive(i, best);
    std::vector<double> score(ndb, 0.0);
    for (size_t s = 0; s < q.seg_image.size(); ++s)
      if (q.seg_image[s] == static_cast<int>(i))
        for (const auto& [sim, d] : top[s]) score[db.seg_image[d]] += (sim - lo) / (hi - lo);
    hits_seg += positive(i, std::max_element(score.begin(), score.end()) - score.begin());
  }
  const double r_global = double(hits_global) / with_pos, r_seg = double(hits_seg) / with_pos;
  RecordProperty("global_r1", std::to_string(r_global));
  RecordProperty("segvlad_o0_r1", std::to_string(r_seg));
  // The fixture: SegVLAD o0 0.66 vs global 0.41. This world (seed 5): 0.66 vs 0.38.
  EXPECT_GT(r_seg, r_global + 0.15) << "SegVLAD o0 R@1 " << r_seg << ", global VLAD R@1 " << r_global;
}

TEST(SynthSmall, CollinearImagesAndPitts30kShapes) {
  const fs::path dir = test::TempDir();
  SynthOptions o = SynthOptions::Preset("tiny");
  o.with_collinear = true;
  o.db = 6;
  o.queries = 7;  // one without positives
  const SynthSummary s = WriteSynthDataset(o, dir / "collinear");
  const json world = ReadJson(dir / "collinear" / "world.json");
  int collinear = 0;
  for (const auto& e : world["edge_cases"]) {
    if (e["kind"] != "collinear") continue;
    ++collinear;
    const ImageMasks m = MaskCache(e["split"] == "r" ? s.paths.db_masks : s.paths.q_masks).Read(e["name"]);
    ASSERT_GE(m.count(), 4u);
    const auto c = MaskCentroids(m.bits.data(), m.count(), m.height, m.width);
    for (const auto& p : c) EXPECT_EQ(p[1], c[0][1]);  // one horizontal line
    EXPECT_TRUE(DelaunayDegenerate(c));
  }
  EXPECT_EQ(collinear, 2);

  SynthOptions p = SynthOptions::Preset("pitts30k");
  p.db = 1;
  p.queries = 1;
  p.dim = 16;
  const SynthSummary ps = WriteSynthDataset(p, dir / "pitts");
  const ImageMasks m = MaskCache(ps.paths.db_masks).Read(MaskCache(ps.paths.db_masks).ImageNames()[0], false, 240, 320);
  EXPECT_GT(m.count(), 50u);   // ~87 masks per image
  EXPECT_LT(m.count(), 130u);
  const FeatureCache f(ps.paths.q_features);
  EXPECT_EQ(f.Shape(f.ImageNames()[0]), (std::array<int64_t, 3>{16, 34, 45}));
  EXPECT_EQ(LoadTorchTensor(ps.paths.vocabulary).shape, (std::vector<int64_t>{32, 16}));
  EXPECT_EQ(ReadJson(dir / "pitts" / "gt.json")["positives"][0], json::array({0}));
  EXPECT_EQ(ps.paths.db_features.filename(), "synthpitts30k_r_dino_640.h5");
  EXPECT_EQ(ps.paths.db_masks.filename(), "synthpitts30k_r_masks_320.h5");
  fs::remove_all(dir);  // ~15 MB of masks
}

}  // namespace
}  // namespace vpr::synth
