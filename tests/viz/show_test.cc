// Pictures of real runs on a tiny synthetic world: synth's images, recomputed matches and SuperSegments,
// frames that follow the ground truth, overlays, placeholders, the segments picture and the image check.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "datasets/dataset.h"
#include "report/results.h"
#include "synth/images.h"
#include "synth/synth.h"
#include "test_support.h"
#include "viz/draw.h"
#include "viz/image_check.h"
#include "viz/segments_picture.h"
#include "viz/show.h"
#include "viz_world.h"

namespace vpr::viz {
namespace {

cv::Vec3b Px(const cv::Mat& m, cv::Point p) { return m.at<cv::Vec3b>(p); }
cv::Vec3b Bgr(const cv::Scalar& s) { return cv::Vec3b(uchar(s[0]), uchar(s[1]), uchar(s[2])); }

const RecomputedRun& SegvladRun() {
  static const RecomputedRun run = Recompute(test::TinyVizWorld().segvlad(), {});
  return run;
}

TEST(SynthImages, EveryViewIsAJpegOfTheInputSizeAndTheSameOnEveryRun) {
  const auto& w = test::TinyVizWorld();
  const Dataset ds = LoadDatasetFile(w.data / "dataset.yaml", MakeDatasetContext(w.data.string()));
  EXPECT_TRUE(fs::equivalent(ds.db_dir, w.data / "images" / "db")) << ds.db_dir;
  for (const auto& name : {ds.db_images.front(), ds.db_images.back()}) {
    const cv::Mat img = cv::imread((ds.db_dir / name).string());
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_EQ(img.size(), cv::Size(224, 168));
  }
  EXPECT_FALSE(cv::imread((ds.q_dir / ds.q_images[3]).string()).empty());
  // Deterministic: a second world from the same options has byte-identical pictures.
  const fs::path again = test::TempDir();
  const synth::World world = synth::BuildWorld(synth::SynthOptions::Preset("tiny"));
  synth::WriteViewImages(world, again, 2);
  EXPECT_EQ(ReadFile(again / "images" / "db" / ds.db_images[5]), ReadFile(ds.db_dir / ds.db_images[5]));
  // The render is the world's labels in colour: the sky colour at the top-left pixel of every view.
  const std::vector<uint8_t> px = synth::RenderViewBgr(world, world.db[0]);
  const auto sky = synth::EntityColour(world, world.places[world.db[0].place].sky);
  EXPECT_EQ(px[0], sky[0]);
  EXPECT_EQ(px[2], sky[2]);
}

TEST(SynthImages, NoImagesOptionWritesNoFolderAndNoDirKeys) {
  synth::SynthOptions o = synth::SynthOptions::Preset("tiny");
  o.db = 10;
  o.queries = 5;
  o.edge_cases = false;
  o.images = false;
  const fs::path d = test::TempDir();
  synth::WriteSynthDataset(o, d);
  EXPECT_FALSE(fs::exists(d / "images"));
  EXPECT_EQ(ReadFile(d / "dataset.yaml").find("db_dir"), std::string::npos);
}

TEST(Retrieval, SuperSegmentsOfOrderZeroAreTheMasksAndGrowWithTheOrder) {
  const RecomputedRun& run = SegvladRun();
  const Dataset& ds = run.dataset;
  const MaskCache cache(ds.Caches("dinov2_vitg14").db_masks);
  const ImageMasks masks = cache.Read(ds.db_images[0]);
  const GridMapping grid(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  RegionOptions r;
  r.order = 0;
  const auto o0 = SuperSegmentMasks(masks, r, grid);
  ASSERT_EQ(o0.size(), masks.count());
  for (size_t s = 0; s < masks.count(); ++s)
    EXPECT_EQ(cv::countNonZero(o0[s] != MaskFromBits(masks.mask(s), masks.height, masks.width)), 0) << s;
  r.order = 1;
  const auto o1 = SuperSegmentMasks(masks, r, grid);
  int grown = 0;
  for (size_t s = 0; s < masks.count(); ++s) {
    EXPECT_EQ(cv::countNonZero(o0[s] & ~o1[s]), 0);  // the base segment is part of its SuperSegment
    grown += cv::countNonZero(o1[s]) > cv::countNonZero(o0[s]);
  }
  EXPECT_GT(grown, 0);
  // Sources whose rows are not SuperSegments of the masks draw no overlays.
  r.source = RegionSourceKind::kGlobal;
  EXPECT_TRUE(SuperSegmentMasks(masks, r, grid).empty());
}

TEST(Retrieval, MatchedPairsAreBestFirstAndReproduceTheRecordedRanking) {
  const RecomputedRun& run = SegvladRun();
  EXPECT_EQ(run.result["predictions"].get<std::vector<std::vector<int64_t>>>(), run.out.ranking.images);
  const int64_t top = run.out.ranking.images[0][0];
  const auto pairs = MatchedPairs(run, 0, top, 3);
  ASSERT_FALSE(pairs.empty());
  for (size_t i = 1; i < pairs.size(); ++i) EXPECT_GE(pairs[i - 1].similarity, pairs[i].similarity);
  for (const auto& p : pairs) {
    EXPECT_LE(p.similarity, 1.0 + 1e-6);
    EXPECT_LT(p.query_segment, run.out.q.offsets[1] - run.out.q.offsets[0]);
    EXPECT_LT(p.db_segment, run.out.db.offsets[top + 1] - run.out.db.offsets[top]);
  }
}

TEST(Show, ChoosesBestWorstAndDisagreeingQueriesFromFirstHits) {
  nlohmann::ordered_json a, b;
  a["first_hit"] = {0, 3, -1, -2, 0, 1};
  b["first_hit"] = {1, 3, 0, -2, 0, 0};
  ShowOptions o;
  o.queries = {4};
  o.best = 2;
  o.worst = 2;
  const auto c = ChooseQueries(a, &b, o);
  std::vector<std::pair<std::string, int64_t>> got;
  for (const auto& x : c) got.emplace_back(x.kind, x.query);
  const std::vector<std::pair<std::string, int64_t>> want = {{"query", 4},    {"best", 0},     {"best", 4},
                                                             {"worst", 2},    {"worst", 1},    {"disagree", 0},
                                                             {"disagree", 2}, {"disagree", 5}};
  EXPECT_EQ(got, want);
  o.queries = {6};
  EXPECT_THROW_WITH(ChooseQueries(a, nullptr, o), "query 6 is out of range", "6 queries");
}

TEST(Show, QueryPictureFramesFollowTheGroundTruthAndOverlaysAreDrawn) {
  const RecomputedRun& run = SegvladRun();
  ShowOptions o;
  for (int64_t q = 0; q < 4; ++q) {
    const Picture pic = QueryPictureOf(run, q, o);
    const auto ranked = run.result["predictions"][q].get<std::vector<int64_t>>();
    ASSERT_EQ(pic.ranked.size(), std::min<size_t>(5, ranked.size()));
    const auto& pos = run.dataset.gt.positives[q];
    for (size_t i = 0; i < pic.ranked.size(); ++i) {
      const bool positive = std::binary_search(pos.begin(), pos.end(), ranked[i]);
      EXPECT_EQ(Px(pic.image, pic.ranked[i].tl() + cv::Point(2, 2)), Bgr(positive ? kPositiveColour : kNegativeColour))
          << "query " << q << " rank " << i;
    }
    ASSERT_EQ(pic.pairs.size(), 2u);
    // The pair rows show the same images as the first row, with the matched segments tinted: the pair row's
    // query and database tiles differ from the plain ones inside their frames.
    auto tinted = [&](const cv::Rect& plain, const cv::Rect& overlaid) {
      const cv::Rect inner(kFrameThickness, kFrameThickness, plain.width - 2 * kFrameThickness,
                           plain.height - 2 * kFrameThickness);
      cv::Mat diff;
      cv::absdiff(pic.image(plain)(inner), pic.image(overlaid)(inner), diff);
      return cv::countNonZero(diff.reshape(1));
    };
    ASSERT_EQ(pic.pairs[0].first.size(), pic.query.size());
    EXPECT_GT(tinted(pic.query, pic.pairs[0].first), 100) << "query " << q;
    EXPECT_GT(tinted(pic.ranked[0], pic.pairs[0].second), 100) << "query " << q;
    EXPECT_GT(tinted(pic.ranked[1], pic.pairs[1].second), 100) << "query " << q;
  }
}

TEST(Show, MissingImagesBecomePlaceholdersAndDisagreementsStackBothResults) {
  const auto& w = test::TinyVizWorld();
  // A copy of the result pointing at a descriptor whose image folder lacks everything.
  const fs::path dir = test::TempDir();
  std::string yaml = ReadFile(w.data / "dataset.yaml");
  yaml.replace(yaml.find("db_dir: images/db"), 17, "db_dir: " + (dir / "none").string());
  WriteFileAtomic(w.data / "dataset-noimages.yaml", yaml);
  RecomputeOptions ro;
  ro.dataset = w.data / "dataset-noimages.yaml";
  const RecomputedRun run = Recompute(w.segvlad(), ro);
  const Picture pic = QueryPictureOf(run, 0, {});
  const cv::Rect& r = pic.ranked[0];
  EXPECT_EQ(Px(pic.image, {r.x + r.width / 2, r.br().y - 12}), Bgr(kPlaceholderColour));
  EXPECT_NE(Px(pic.image, {pic.query.x + pic.query.width / 2, pic.query.br().y - 12}), Bgr(kPlaceholderColour));

  ShowOptions o;
  o.disagree = w.anyloc();
  o.best = 1;
  const auto files = WriteShowPictures(w.segvlad(), o, {}, dir / "pictures");
  ASSERT_GE(files.size(), 2u);
  EXPECT_EQ(files[0].filename().string().substr(5), "-best-1.png");
  const cv::Mat best = cv::imread(files[0].string()), dis = cv::imread(files[1].string());
  ASSERT_FALSE(best.empty());
  ASSERT_FALSE(dis.empty());
  EXPECT_GT(dis.rows, best.rows);  // two pictures, one above the other
}

TEST(SegmentsPicture, OneSegmentGrowsWithTheOrder) {
  const auto& w = test::TinyVizWorld();
  const Dataset ds = LoadDatasetFile(w.data / "dataset.yaml", MakeDatasetContext(w.data.string()));
  SegmentsPictureOptions o;
  const SegmentsPicture pic = DatasetSegmentsPicture(ds, "dinov2_vitg14", ds.q_images[2], o);
  ASSERT_EQ(pic.members.size(), 4u);
  EXPECT_EQ(pic.members[0], 1);
  for (size_t i = 1; i < pic.members.size(); ++i) EXPECT_GE(pic.members[i], pic.members[i - 1]);
  EXPECT_GT(pic.members[3], 1);
  EXPECT_GT(pic.image.cols, 4 * o.tile_height);
  EXPECT_THROW_WITH(DatasetSegmentsPicture(ds, "dinov2_vitg14", "nope.jpg", o), "nope.jpg", "neither masks cache");
  EXPECT_THROW_WITH(ParseOrderRange("3..1", &o), "3..1");
}

TEST(ImageCheck, ReportsMissingUndecodableAndWrongSizedImages) {
  const auto& w = test::TinyVizWorld();
  const fs::path data = test::TempDir();
  fs::copy(w.data, data, fs::copy_options::recursive);
  const DatasetContext ctx = MakeDatasetContext(data.string());
  const Dataset ds = LoadDatasetFile(data / "dataset.yaml", ctx);
  auto errors = [&] {
    std::string all;
    for (const auto& i : CheckImageFiles(LoadDatasetFile(data / "dataset.yaml", ctx)))
      if (i.severity == Severity::kError) all += i.message + "\n";
    return all;
  };
  EXPECT_EQ(errors(), "");
  fs::remove(ds.db_dir / ds.db_images[1]);
  WriteFileAtomic(ds.db_dir / ds.db_images[2], "garbage");
  cv::imwrite((ds.q_dir / ds.q_images[0]).string(), cv::Mat(10, 12, CV_8UC3, cv::Scalar(1, 2, 3)));
  const std::string e = errors();
  EXPECT_NE(e.find("1 of 40 files missing"), std::string::npos) << e;
  EXPECT_NE(e.find(ds.db_images[1]), std::string::npos) << e;
  EXPECT_NE(e.find("do not decode (" + ds.db_images[2]), std::string::npos) << e;
  EXPECT_NE(e.find(ds.q_images[0] + " is 12x10"), std::string::npos) << e;
  EXPECT_NE(e.find("224x168"), std::string::npos) << e;
}

}  // namespace
}  // namespace vpr::viz
