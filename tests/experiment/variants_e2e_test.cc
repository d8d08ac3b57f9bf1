// Every variant of issue 6 end to end through RunPipeline on the synthetic `tiny` world: region sources,
// aggregations, the IoU filter, object-of-interest queries and evaluation conventions. Small and fast; the
// assertions are on what each variant must do (segment counts, the canonical string, psi = 1 = no filter),
// not on recall values.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "datasets/dataset.h"
#include "aggregate/pooling.h"
#include "experiment/pipeline.h"
#include "io/caches.h"
#include "segments/grid_nearest.h"
#include "segments/region_source.h"
#include "synth/synth.h"
#include "synth/variants.h"
#include "pca_sample_support.h"
#include "test_support.h"

namespace vpr {
namespace {

class Variants : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("vprbench-variants-" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    synth::SynthOptions o = synth::SynthOptions::Preset("tiny");
    o.threads = 2;
    synth::WriteSynthDataset(o, *root_);
    synth::WriteSynthVariantFiles(synth::BuildWorld(o), *root_);  // OOI annotations, global descriptors
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static Dataset Load() {
    DatasetContext ctx;
    ctx.data_root = *root_;
    return LoadDatasetFile(*root_ / "dataset.yaml", ctx);
  }
  static RunOutput Run(const PipelineConfig& c, const Dataset& ds, int threads = 2) {
    DatasetContext ctx;
    ctx.data_root = *root_;
    RunOptions o;
    o.threads = threads;
    return RunPipeline(ds, c, ctx, o);
  }
  static PipelineConfig Base(RegionSourceKind source = RegionSourceKind::kSam) {
    PipelineConfig c = PipelineConfig::Defaults(source);
    c.pca.fit.n_components = 32;
    c.eval.recall_at = {1, 5};
    return c;
  }
  static fs::path* root_;
};
fs::path* Variants::root_ = nullptr;

void ExpectSane(const RunOutput& out, const PipelineConfig& c) {
  EXPECT_EQ(out.result["config"], c.CanonicalString());
  EXPECT_EQ(PipelineConfig::FromCanonicalString(out.result["config"]), c.Normalized());
  for (double r : out.recall.recall) {
    EXPECT_GE(r, 0.0);
    EXPECT_LE(r, 1.0);
  }
}

TEST_F(Variants, PatchesGiveTheLayoutCountPerImage) {
  const Dataset ds = Load();
  PipelineConfig c = Base(RegionSourceKind::kPatches);
  c.regions.patch_size = 64;  // 224 x 168 -> 4 x 3 patches (the last row and column cut)
  const RunOutput out = Run(c, ds);
  ExpectSane(out, c);
  EXPECT_EQ(out.db.segments(), static_cast<int64_t>(ds.db_images.size()) * 12);
  EXPECT_EQ(out.q.segments(), static_cast<int64_t>(ds.q_images.size()) * 12);
  EXPECT_DOUBLE_EQ(out.result["segments_per_image"]["database"].get<double>(), 12.0);
  // With an order the 8-neighbourhood expands them (same count, larger regions, other descriptors).
  c.regions.order = 1;
  const RunOutput o1 = Run(c, ds);
  EXPECT_EQ(o1.db.segments(), out.db.segments());
  EXPECT_NE(o1.db.data, out.db.data);
}

TEST_F(Variants, LocalCellsAreSeededAndAutoCountsTheMasks) {
  const Dataset ds = Load();
  PipelineConfig c = Base(RegionSourceKind::kLocal);
  const RunOutput a = Run(c, ds, 1);
  ExpectSane(a, c);
  const int n = a.result["regions_resolved"]["count"].get<int>();
  EXPECT_GE(n, 1);
  EXPECT_EQ(a.db.segments(), static_cast<int64_t>(ds.db_images.size()) * n);
  const RunOutput b = Run(c, ds, 2);
  EXPECT_EQ(a.db.data, b.db.data);  // same cells at any thread count
  c.regions.seed = 7;
  c.regions.count = 5;
  const RunOutput d = Run(c, ds);
  EXPECT_EQ(d.db.segments(), static_cast<int64_t>(ds.db_images.size()) * 5);
  EXPECT_EQ(d.result["seeds"]["regions"], 7);
  EXPECT_THROW_WITH(
      [&] {
        PipelineConfig bad = c;
        bad.regions.order = 1;
        bad.Check();
      }(),
      "regions.order", "local");
}

TEST_F(Variants, EveryAggregationRuns) {
  const Dataset ds = Load();
  for (const auto& [m, dim] : std::vector<std::pair<Aggregation, int>>{{Aggregation::kVladSoft, 32 * 64},
                                                                        {Aggregation::kSap, 64},
                                                                        {Aggregation::kSapMask, 64},
                                                                        {Aggregation::kGem, 64}}) {
    SCOPED_TRACE(std::string(EnumName(m)));
    PipelineConfig c = Base();
    c.regions.order = 1;
    c.pca.enabled = false;
    c.aggregation.method = m;
    const RunOutput out = Run(c, ds);
    ExpectSane(out, c);
    EXPECT_EQ(out.db.dim, dim);
    EXPECT_GT(out.db.segments(), static_cast<int64_t>(ds.db_images.size()));
    // Rows are unit vectors (the pooling methods are normalised like the reference's normalizeFeat).
    double n2 = 0;
    for (int d = 0; d < out.db.dim; ++d) n2 += double(out.db.data[d]) * out.db.data[d];
    EXPECT_NEAR(n2, 1.0, 1e-5);
  }
  // gap pools whole images; with PCA.
  PipelineConfig g = Base(RegionSourceKind::kGlobal);
  g.aggregation.method = Aggregation::kGap;
  const RunOutput out = Run(g, ds);
  ExpectSane(out, g);
  EXPECT_EQ(out.db.segments(), static_cast<int64_t>(ds.db_images.size()));
  EXPECT_EQ(out.result["vocabulary"], nullptr);  // pooling needs no vocabulary
  PipelineConfig bad = Base();
  bad.aggregation.method = Aggregation::kGap;
  EXPECT_THROW_WITH(bad.Check(), "gap", "global");
}

// SPEC 1.4 below ratio 1 on the synthetic world: sampling only the picked SuperSegments fits the PCA fitted on
// the rows picked from the full descriptions, for hard and soft VLAD.
TEST_F(Variants, PcaSampleOfTheSampledRowsOnlyEqualsTheFullPath) {
  const Dataset ds = Load();
  DatasetContext ctx;
  ctx.data_root = *root_;
  for (Aggregation m : {Aggregation::kVladHard, Aggregation::kVladSoft}) {
    SCOPED_TRACE(std::string(EnumName(m)));
    PipelineConfig c = Base();
    c.regions.order = 3;
    c.aggregation.method = m;
    c.pca.max_samples = 150;
    test::ExpectPipelinePcaFromFullPath(ds, c, ctx, test::TempDir());
  }
}

// index.spec ivf-gemm:NLIST:recall=R through the pipeline: the result names the NPROBE chosen, and the matches
// are those of that fixed NPROBE at any thread count.
TEST_F(Variants, TunedIvfGemmReportsItsNprobe) {
  const Dataset ds = Load();
  PipelineConfig c = Base();
  c.index.search_k = 20;
  c.ranking.segments_per_query = 20;
  c.index.spec = "ivf-gemm:8:recall=1";
  const RunOutput tuned = Run(c, ds, 1);
  ExpectSane(tuned, c);
  EXPECT_EQ(tuned.result["index"]["spec"], "ivf-gemm:8:recall=1");
  const int nprobe = tuned.result["index"]["nprobe"].get<int>();
  EXPECT_GE(nprobe, 1);
  EXPECT_LE(nprobe, 8);
  EXPECT_EQ(tuned.result["index"]["tuning"]["sample_recall"].get<double>(), 1.0);
  EXPECT_GT(tuned.result["index"]["tuning"]["sample_rows"].get<int64_t>(), 0);
  EXPECT_TRUE(tuned.result["time_s"].contains("index_tune"));
  EXPECT_EQ(Run(c, ds, 2).matches.labels, tuned.matches.labels);  // any thread count
  // The same as the fixed NPROBE it chose (measured: 7 of 8), whose spec carries no tuning fields.
  c.index.spec = "ivf-gemm:8:" + std::to_string(nprobe);
  const RunOutput fixed = Run(c, ds);
  EXPECT_EQ(fixed.matches.labels, tuned.matches.labels);
  EXPECT_EQ(fixed.matches.distances, tuned.matches.distances);
  EXPECT_FALSE(fixed.result["index"].contains("nprobe"));
  c.index.spec = "ivf-gemm:8:1";
  EXPECT_NE(Run(c, ds).matches.labels, tuned.matches.labels);  // so the choice mattered
}

TEST_F(Variants, IouFilterKeepsEverythingAtOneAndFewerBelow) {
  const Dataset ds = Load();
  PipelineConfig c = Base();
  c.pca.enabled = false;
  const RunOutput all = Run(c, ds);
  c.iou_filter.psi = 1.0;
  EXPECT_EQ(Run(c, ds).db.data, all.db.data);
  c.iou_filter.psi = 0.4;
  const RunOutput some = Run(c, ds);
  ExpectSane(some, c);
  EXPECT_LT(some.db.segments(), all.db.segments());
  EXPECT_EQ(some.q.segments(), all.q.segments());  // database side only
  EXPECT_EQ(some.result["segments"]["database_before_iou_filter"], all.db.segments());
  EXPECT_LT(some.result["storage_bytes"].get<int64_t>(), all.result["storage_bytes"].get<int64_t>());
  EXPECT_TRUE(some.result.contains("retrieval_ms_per_query"));
}

// aggregation_options.nearest_grid: SAP over the nearest-resized masks (the paper's rule), checked against the
// kernels by hand: per database image the SuperSegments with a patch, each the L2-normalised mean of the
// normalised features on its nearest-rule grid row.
TEST_F(Variants, SapNearestGridRuleFollowsTheKernel) {
  const Dataset ds = Load();
  PipelineConfig c = Base();
  c.aggregation.method = Aggregation::kSap;
  c.regions.order = 0;
  c.pca.enabled = false;
  const RunOutput any = Run(c, ds);
  c.aggregation.nearest_grid = true;
  const RunOutput out = Run(c, ds);
  ExpectSane(out, c);
  EXPECT_NE(out.result["config"].get<std::string>().find("agg=sap:nearest|"), std::string::npos);
  EXPECT_EQ(out.result["options"]["aggregation_options"]["nearest_grid"], true);
  const CacheFiles& files = ds.Caches(c.backbone);
  const MaskCache masks(files.db_masks);
  const FeatureCache feats(files.db_features);
  const GridMapping grid(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  int64_t total = 0;
  bool differs = false;
  for (size_t i = 0; i < ds.db_images.size(); ++i) {
    const ImageMasks m = masks.Read(ds.db_images[i], false, ds.sam_height, ds.sam_width);
    const FeatureGrid g = feats.Read(ds.db_images[i], grid.grid_h(), grid.grid_w(), out.db.dim);
    const RegionSet M = MasksToGridNearest(m, g.h, g.w);
    std::vector<int> rows;
    for (int s = 0; s < M.rows(); ++s)
      if (M.RowCount(s) > 0) rows.push_back(s);
    const std::vector<double> pooled = SegmentAveragePool(NormalizedPatchFeatures(g), g.dim, SelectRows(M, rows));
    ASSERT_EQ(out.db.offsets[i + 1] - out.db.offsets[i], static_cast<int64_t>(rows.size())) << ds.db_images[i];
    for (size_t r = 0; r < rows.size(); ++r) {
      double n2 = 0;
      for (int d = 0; d < g.dim; ++d) n2 += pooled[r * g.dim + d] * pooled[r * g.dim + d];
      for (int d = 0; d < g.dim; ++d) {
        const float got = out.db.data[(out.db.offsets[i] + r) * g.dim + d];
        EXPECT_NEAR(got, pooled[r * g.dim + d] / std::sqrt(n2), 1e-6) << ds.db_images[i] << " row " << r;
        if (out.db.offsets[i + 1] - out.db.offsets[i] == any.db.offsets[i + 1] - any.db.offsets[i])
          differs = differs || got != any.db.data[(any.db.offsets[i] + r) * g.dim + d];
      }
    }
    total += static_cast<int64_t>(rows.size());
  }
  EXPECT_EQ(out.db.segments(), total);
  EXPECT_TRUE(differs);  // the two grid rules give other regions, hence other descriptors
  // Only with sap on sam.
  PipelineConfig bad = c;
  bad.aggregation.method = Aggregation::kGem;
  EXPECT_THROW_WITH(Run(bad, ds), "aggregation_options.nearest_grid");
}

// Table 4's four methods on object queries: one object per query (a box in the middle of the query image).
TEST_F(Variants, ObjectQueriesExpressTable4) {
  Dataset ds = Load();
  ds.objects.clear();
  for (const auto& q : ds.q_images) {
    OoiObject o;
    o.id = "obj-" + q;
    o.image = q;
    o.shape = "box";
    o.width = ds.sam_width;
    o.height = ds.sam_height;
    o.mask.assign(static_cast<size_t>(o.width) * o.height, 0);
    for (int y = o.height / 4; y < 3 * o.height / 4; ++y)
      for (int x = o.width / 4; x < 3 * o.width / 4; ++x) o.mask[static_cast<size_t>(y) * o.width + x] = 1;
    ds.objects.push_back(std::move(o));
  }
  const int64_t nq = static_cast<int64_t>(ds.q_images.size());
  PipelineConfig segvlad = Base();
  segvlad.regions.source = RegionSourceKind::kObject;
  PipelineConfig order0 = segvlad;
  order0.regions.order = 0;
  PipelineConfig s2g = order0;
  s2g.regions.object_query = ObjectQuery::kSegmentToGlobal;
  s2g.pca.enabled = false;
  PipelineConfig g2g = Base(RegionSourceKind::kGlobal);
  for (const PipelineConfig* c : {&segvlad, &order0, &s2g, &g2g}) {
    SCOPED_TRACE(c->CanonicalString());
    const RunOutput out = Run(*c, ds);
    ExpectSane(out, *c);
    EXPECT_EQ(out.q.segments(), nq);  // one query descriptor per object
  }
  EXPECT_EQ(Run(s2g, ds).db.segments(), static_cast<int64_t>(ds.db_images.size()));
  // Without objects the source is refused before any work.
  EXPECT_THROW_WITH(Run(segvlad, Load()), "regions.source: object", "ooi");
}

TEST_F(Variants, PrecomputedGlobalDescriptorsAndTheOoiDataset) {
  const Dataset ds = Load();
  PipelineConfig c = Base(RegionSourceKind::kPrecomputed);
  c.regions.descriptors = "global_descriptors.h5";  // relative to the dataset root
  const RunOutput out = Run(c, ds);
  ExpectSane(out, c);
  EXPECT_EQ(out.db.segments(), static_cast<int64_t>(ds.db_images.size()));
  EXPECT_EQ(out.result["precomputed"]["method"], "synth-gap");
  EXPECT_FALSE(c.pca.enabled);
  // The synthetic OOI descriptor (adapter ooi) runs with regions.source: object.
  DatasetContext ctx;
  ctx.data_root = *root_;
  const Dataset ooi = LoadDatasetFile(*root_ / "dataset_ooi.yaml", ctx);
  PipelineConfig o = Base();
  o.regions.source = RegionSourceKind::kObject;
  const RunOutput r = Run(o, ooi);
  EXPECT_EQ(r.q.segments(), static_cast<int64_t>(ooi.q_images.size()));
}

// caches.B.sam_size: a backbone whose masks have their own resolution (table 10's FastSAM 480x640). The tiny
// world's masks (112x84) upsampled 2x by nearest are 224x168, the DINO input size, so they map onto the grid
// exactly as the originals do: same descriptors, but the result records the backbone's mask size.
TEST_F(Variants, MasksAtTheirOwnResolutionFollowTheirSamSize) {
  Dataset ds = Load();
  CacheFiles hi = ds.Caches("dinov2_vitg14");
  const fs::path dir = test::TempDir();
  for (auto [from, to] : {std::pair{&hi.db_masks, dir / "db_x2.h5"}, std::pair{&hi.q_masks, dir / "q_x2.h5"}}) {
    const MaskCache in(*from);
    MaskCacheWriter out(to);
    for (const auto& name : in.ImageNames()) {
      const ImageMasks m = in.Read(name);
      std::vector<uint8_t> bits(m.count() * 4 * m.height * m.width);
      for (size_t k = 0; k < m.count(); ++k)
        for (int r = 0; r < 2 * m.height; ++r)
          for (int c = 0; c < 2 * m.width; ++c)
            bits[(k * 2 * m.height + r) * 2 * m.width + c] = m.mask(k)[(r / 2) * m.width + c / 2];
      out.Add(name, 2 * m.height, 2 * m.width, bits);
    }
    out.Close();
    *from = to;
  }
  hi.sam_width = 2 * ds.sam_width;
  hi.sam_height = 2 * ds.sam_height;
  ds.caches["fastsam_x2"] = hi;
  PipelineConfig c = Base();
  c.regions.order = 1;
  c.pca.enabled = false;
  const RunOutput base = Run(c, ds);
  c.backbone = "fastsam_x2";
  const RunOutput x2 = Run(c, ds);
  EXPECT_EQ(x2.db.data, base.db.data);
  EXPECT_EQ(x2.q.data, base.q.data);
  EXPECT_EQ(x2.result["dataset"]["sam_size"], (nlohmann::json{2 * ds.sam_width, 2 * ds.sam_height}));
  EXPECT_EQ(base.result["dataset"]["sam_size"], (nlohmann::json{ds.sam_width, ds.sam_height}));
  DatasetContext ctx;
  ctx.data_root = *root_;
  EXPECT_EQ(RunIdentity(ds, c, ctx), x2.result["run_id"]);  // the runner's identity is the pipeline's
  // The same masks declared at the dataset's size are refused by the cache reader, naming the sizes.
  ds.caches["fastsam_x2"].sam_width = 0;
  EXPECT_THROW_WITH(Run(c, ds), "db_x2.h5");
  // Object annotations are rasterised at the dataset's sam_size: refused.
  Dataset ooi = LoadDatasetFile(*root_ / "dataset_ooi.yaml", ctx);
  hi.sam_width = 2 * ooi.sam_width;
  ooi.caches["fastsam_x2"] = hi;
  PipelineConfig o = Base();
  o.backbone = "fastsam_x2";
  EXPECT_THROW_WITH(Run(o, ooi), "fastsam_x2", "object annotations");
}

// The descriptor key `caches.B.sam_size` is read and checked.
TEST(DatasetCaches, BackboneSamSizeIsParsedAndChecked) {
  const fs::path root = test::TempDir();
  const std::string base = "name: x\nroot: .\nadapter: index-pairs\ndb_images: db.txt\nq_images: q.txt\n"
                           "ground_truth: {}\ncaches:\n  fastsam_480:\n    db_masks: a.h5\n    q_masks: b.h5\n"
                           "    db_features: c.h5\n    q_features: d.h5\n";
  WriteFileAtomic(root / "db.txt", "a.jpg\n");
  WriteFileAtomic(root / "q.txt", "a.jpg\n");
  WriteFileAtomic(root / "x.yaml", base + "    sam_size: [640, 480]\n");
  DatasetContext ctx;
  ctx.data_root = root;
  const Dataset ds = LoadDatasetFile(root / "x.yaml", ctx);
  EXPECT_EQ(ds.Caches("fastsam_480").sam_width, 640);
  EXPECT_EQ(ds.Caches("fastsam_480").sam_height, 480);
  EXPECT_EQ(ds.Caches("dinov2_vitg14").sam_width, 0);  // the dataset's
  WriteFileAtomic(root / "y.yaml", base + "    sam_size: [640, 0]\n");
  EXPECT_THROW_WITH(LoadDatasetFile(root / "y.yaml", ctx), "caches.fastsam_480", "sam_size", "[640, 0] must be positive");
}

// Each database descriptor part is preceded by its IoU table part (experiment/iou_tables.h): a part without
// its tables, or tables without their part (a kill between the two writes), is recomputed, and the results
// equal those of the uninterrupted run.
TEST_F(Variants, DescriptorPartsWithoutTheirTablesAreRecomputed) {
  const Dataset ds = Load();
  PipelineConfig c = Base();
  c.iou_filter.psi = 0.5;
  DatasetContext ctx;
  ctx.data_root = *root_;
  RunOptions o;
  o.threads = 2;
  o.work_dir = test::TempDir();
  o.part_bytes = 16 << 10;  // several parts
  const RunOutput first = RunPipeline(ds, c, ctx, o);
  const fs::path dir = CellArtefactDirs(ds, c, ctx, o.work_dir).descriptors;
  std::vector<fs::path> parts, extras;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("db-extra-", 0) == 0) {
      extras.push_back(e.path());
    } else if (f.rfind("db-", 0) == 0) {
      parts.push_back(e.path());
    }
  }
  std::sort(parts.begin(), parts.end());
  std::sort(extras.begin(), extras.end());
  ASSERT_GE(parts.size(), 3u);
  ASSERT_EQ(extras.size(), parts.size());
  fs::remove(parts[1]);   // tables without their descriptors
  fs::remove(extras[2]);  // descriptors without their tables
  const auto kept = fs::last_write_time(parts[0]);
  const RunOutput again = RunPipeline(ds, c, ctx, o);
  EXPECT_EQ(again.db.data, first.db.data);
  EXPECT_EQ(again.db.offsets, first.db.offsets);
  EXPECT_EQ(again.ranking.images, first.ranking.images);
  EXPECT_TRUE(fs::exists(parts[1]) && fs::exists(extras[2]));
  EXPECT_EQ(fs::last_write_time(parts[0]), kept);  // the complete pair before them was reused
}

TEST_F(Variants, MapVocabularyIsBuiltOnceAndReused) {
  const Dataset ds = Load();
  PipelineConfig c = Base();
  c.regions.order = 1;
  c.pca.enabled = false;
  c.vocabulary = "build-map";
  c.vocabulary_options.clusters = 8;
  c.vocabulary_options.iterations = 5;
  const fs::path work = test::TempDir();
  DatasetContext ctx;
  ctx.data_root = *root_;
  RunOptions o;
  o.threads = 2;
  o.work_dir = work;
  const RunOutput a = RunPipeline(ds, c, ctx, o);
  ExpectSane(a, c);
  EXPECT_EQ(a.db.dim, 8 * 64);
  const fs::path file = a.result["vocabulary"]["path"].get<std::string>();
  EXPECT_TRUE(fs::exists(file));
  EXPECT_TRUE(a.result["vocabulary"]["sources"][0]["map_rule"].get<bool>());
  const RunOutput b = RunPipeline(ds, c, ctx, o);  // reads the c_centers.pt back
  EXPECT_FALSE(b.result["vocabulary"].contains("build"));
  EXPECT_EQ(a.db.data, b.db.data);
  fs::remove_all(work);
}

TEST_F(Variants, JunkCountedAsMissNeverRaisesRecall) {
  Dataset ds = Load();
  // Three non-positive database images of each query are junk.
  for (size_t q = 0; q < ds.gt.junk.size(); ++q) {
    const auto& pos = ds.gt.positives[q];
    ds.gt.junk[q].clear();
    for (int64_t i = 0; i < static_cast<int64_t>(ds.db_images.size()) && ds.gt.junk[q].size() < 3; ++i)
      if (std::find(pos.begin(), pos.end(), i) == pos.end()) ds.gt.junk[q].push_back(i);
  }
  PipelineConfig c = Base();
  c.pca.enabled = false;
  const RunOutput removed = Run(c, ds);
  c.eval.junk = JunkRule::kMiss;
  const RunOutput missed = Run(c, ds);
  for (size_t k = 0; k < removed.recall.recall.size(); ++k) EXPECT_LE(missed.recall.recall[k], removed.recall.recall[k]);
  EXPECT_EQ(missed.result["options"]["eval"]["junk"], "miss");
}

}  // namespace
}  // namespace vpr
