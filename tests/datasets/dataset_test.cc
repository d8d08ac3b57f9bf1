// The descriptor loader: name / alias / file / inline resolution, `extends`, the common keys, image lists,
// caches and vocabularies, and the errors for bad descriptors.
#include "datasets/dataset.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "datasets/image_lists.h"
#include "io/caches.h"
#include "io/npy.h"
#include "layouts.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

DatasetContext Ctx(const fs::path& data_root) {
  DatasetContext c;
  c.data_root = data_root;
  c.descriptors_dir = DefaultDescriptorsDir();
  return c;
}

YAML::Node Yaml(const std::string& s) { return YAML::Load(s); }

TEST(Descriptors, EveryPaperDatasetIsKnown) {
  const auto names = KnownDatasets(Ctx(""));
  for (const char* n : {"baidu", "amstertime", "pitts30k", "msls_cph", "msls_sf", "sfxl", "17places", "vpair",
                        "insideout", "roxford5k", "rparis6k", "baidu_ooi", "17places_r5", "roxford5k_hard",
                        "rparis6k_hard"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  // Every descriptor parses (names, keys, adapter options) even without its data: the error is about the
  // missing files, not the descriptor.
  for (const auto& n : names) {
    try {
      LoadDataset(YAML::Node(n), Ctx(test::TempDir()));
      ADD_FAILURE() << n << " loaded without data";
    } catch (const InputError&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << n << ": " << e.what();
    }
  }
}

TEST(Descriptors, AliasesAndSegvladNamesResolve) {
  const fs::path root = test::TempDir();
  test::WriteLayout("pitts30k", root, 3, 2);
  test::WriteLayout("msls_cph", root, 3, 2);
  EXPECT_EQ(LoadDataset(YAML::Node("pitts"), Ctx(root)).name, "pitts30k");
  EXPECT_EQ(LoadDataset(YAML::Node("Pitts30K"), Ctx(root)).name, "pitts30k");
  EXPECT_EQ(LoadDataset(YAML::Node("mslsCPH"), Ctx(root)).name, "msls_cph");
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("tokyo247"), Ctx(root)), "dataset 'tokyo247' is unknown", "pitts30k",
                    "baidu");
}

TEST(Descriptors, InlineOverridesAndExtends) {
  const fs::path root = test::TempDir();
  test::Write17Places(root, 12, 15);
  const Dataset a = LoadDataset(YAML::Node("17places"), Ctx(root));
  EXPECT_EQ(a.gt.radius, 15.0);
  EXPECT_EQ(a.gt.positives[6].size(), 12u);  // 6-15 .. 6+15 clipped to 0..11
  // A mapping naming a known dataset without an adapter refines it.
  const Dataset b = LoadDataset(Yaml("{name: 17places, ground_truth: {window: 5}}"), Ctx(root));
  EXPECT_EQ(b.gt.radius, 5.0);
  EXPECT_EQ(b.gt.positives[6], (std::vector<int64_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
  EXPECT_EQ(b.descriptor.filename(), "17places.yaml");
  // The shipped variant 17places_r5 extends 17places.
  const Dataset c = LoadDataset(YAML::Node("17places_r5"), Ctx(root));
  EXPECT_EQ(c.name, "17places_r5");
  EXPECT_EQ(c.gt.positives, b.gt.positives);
  // `extends` with a file path, and a null override removing a key.
  const fs::path f = root / "mine.yaml";
  WriteFileAtomic(f, "extends: " + (DefaultDescriptorsDir() / "17places.yaml").string() +
                         "\nname: mine\nexpected_counts: null\nground_truth: {window: 0}\n");
  const Dataset d = LoadDatasetFile(f, Ctx(root));
  EXPECT_EQ(d.name, "mine");
  EXPECT_FALSE(d.expected_db.has_value());
  EXPECT_EQ(d.gt.positives[3], (std::vector<int64_t>{3}));
  EXPECT_EQ(d.descriptor, f);
}

TEST(Descriptors, CommonKeysCachesAndVocabulary) {
  const fs::path root = test::TempDir();
  test::WriteLayout("amstertime", root, 3, 3);
  const DatasetContext ctx = Ctx(root);
  const Dataset ds = LoadDataset(YAML::Node("amstertime"), ctx);
  EXPECT_EQ(ds.image_width, 256);
  EXPECT_EQ(ds.sam_width, 256);  // SAM at full resolution for AmsterTime
  EXPECT_EQ(ds.root, root / "AmsterTime");
  EXPECT_EQ(ds.Caches("dinov2_vitg14").db_masks, root / "AmsterTime/out/AmsterTime_new_masks.h5");
  // The fine-tuned backbone shares the masks and has its own features and PCA pickles.
  const CacheFiles& nv = ds.Caches("dinov2_vitb14_nv");
  EXPECT_EQ(nv.q_masks, root / "AmsterTime/out/AmsterTime_old_masks.h5");
  EXPECT_EQ(nv.q_features, root / "AmsterTime/out/AmsterTime_q_dinoNV_256.h5");
  EXPECT_EQ(nv.pca_map, root / "AmsterTime/out/AmsterTime_r_fitted_pca_model_order3_map_dinoNV.pkl");
  EXPECT_EQ(ds.Caches("dinov2_vitg14").pca_domain, root / "AmsterTime/out/AmsterTime_r_fitted_pca_model_order3.pkl");
  EXPECT_THROW_WITH(ds.Caches("radio_v2"), "no caches for backbone 'radio_v2'", "dinov2_vitg14", "dinov2_vitb14_nv");
  const fs::path vroot = root / "cache/vocabulary/dinov2_vitg14/l31_value_c32";
  EXPECT_EQ(ResolveVocabulary(ds, "domain", "dinov2_vitg14", ctx), vroot / "urban/c_centers.pt");
  EXPECT_EQ(ResolveVocabulary(ds, "map", "dinov2_vitb14_nv", ctx), vroot / "AmsterTimeNVFinetuned/c_centers.pt");
  EXPECT_EQ(ResolveVocabulary(ds, "/x/c.pt", "dinov2_vitg14", ctx), fs::path("/x/c.pt"));
  EXPECT_EQ(ds.gt.queries_without_positives, "skip");

  const nlohmann::json j = DatasetSummary(ds);
  EXPECT_EQ(j["positive_rule"], "index-pairs");
  EXPECT_EQ(j["queries_without_positives"], "skip");
  EXPECT_EQ(j["num_db"], 3);

  test::WriteLayout("roxford5k", root, 4, 2);
  const Dataset ox = LoadDataset(YAML::Node("roxford5k"), ctx);
  EXPECT_THROW_WITH(ResolveVocabulary(ox, "domain", "dinov2_vitg14", ctx), "roxford5k", "no domain vocabulary");
  EXPECT_EQ(ResolveVocabulary(ox, "map", "dinov2_vitg14", ctx), vroot / "ROxford5k/c_centers.pt");
}

TEST(Descriptors, GenericDescriptorGetsDefaultCacheNames) {
  const fs::path root = test::TempDir();
  test::TouchImages(root / "mine/db", {"@0@0@a.jpg", "@0@31@b.jpg"});
  test::TouchImages(root / "mine/q", {"@0@5@c.jpg"});
  const Dataset ds = LoadDataset(Yaml("{name: mine, adapter: vg, db_images: db, q_images: q, image_size: [512, 384]}"),
                                 Ctx(root));
  EXPECT_EQ(ds.sam_width, 256);
  EXPECT_EQ(ds.sam_height, 192);
  EXPECT_EQ(ds.Caches("dinov2_vitg14").db_masks, root / "mine/out/mine_r_masks_256.h5");
  EXPECT_EQ(ds.Caches("dinov2_vitg14").q_features, root / "mine/out/mine_q_dino_512.h5");
  EXPECT_EQ(ds.Caches("dinov2_vitb14_nv").db_features, root / "mine/out/mine_r_dinoNV_512.h5");
  EXPECT_EQ(ds.gt.positives[0], (std::vector<int64_t>{0}));  // 5 m from a, 26 m from b
  const Dataset r30 = LoadDataset(Yaml("{name: mine, adapter: vg, db_images: db, q_images: q, "
                                       "ground_truth: {radius: 30}}"), Ctx(root));
  EXPECT_EQ(r30.gt.positives[0], (std::vector<int64_t>{0, 1}));
}

TEST(Descriptors, ImageListsFromFilesAndCaches) {
  const fs::path root = test::TempDir() / "ds";
  fs::create_directories(root);
  WriteFileAtomic(root / "db.txt", "# database\nfolder/a2.jpg\nfolder/a10.jpg\n\n");
  SaveNpy(root / "q.npy", py::NdArray::FromStrings({2}, {"queries/x.jpg", "queries/y.jpg"}));
  const std::string base = "{name: lists, adapter: frame-window, root: " + root.string() +
                           ", ground_truth: {window: 0}, ";
  const Dataset a = LoadDataset(Yaml(base + "db_images: db.txt, q_images: q.npy}"), Ctx(""));
  EXPECT_EQ(a.db_images, (std::vector<std::string>{"a2.jpg", "a10.jpg"}));  // list order as written
  EXPECT_EQ(a.q_images, (std::vector<std::string>{"x.jpg", "y.jpg"}));
  EXPECT_TRUE(a.db_dir.empty());
  // `cache`: the natural-sorted image groups of the masks h5.
  {
    MaskCacheWriter w(root / "out/lists_r_masks_320.h5");
    for (const char* im : {"b10.jpg", "b9.jpg"}) w.Add(im, 2, 2, {1, 0, 0, 0});
    MaskCacheWriter wq(root / "out/lists_q_masks_320.h5");
    wq.Add("c.jpg", 2, 2, {0, 1, 0, 0});
  }
  const Dataset c = LoadDataset(Yaml(base + "db_images: cache, q_images: cache}"), Ctx(""));
  EXPECT_EQ(c.db_images, (std::vector<std::string>{"b9.jpg", "b10.jpg"}));
  EXPECT_EQ(c.q_images, (std::vector<std::string>{"c.jpg"}));
  WriteFileAtomic(root / "dup.txt", "a/x.jpg\nb/x.jpg\n");
  EXPECT_THROW_WITH(LoadDataset(Yaml(base + "db_images: dup.txt, q_images: q.npy}"), Ctx("")), "'a/x.jpg'",
                    "'b/x.jpg'", "same cache key 'x.jpg'");
}

TEST(Descriptors, ErrorsNameTheKeyAndTheFile) {
  const fs::path root = test::TempDir();
  test::WriteLayout("amstertime", root, 2, 2);
  const DatasetContext ctx = Ctx(root);
  EXPECT_THROW_WITH(LoadDataset(Yaml("{extends: amstertime, colour: red}"), ctx), "unknown key 'colour'");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{extends: amstertime, ground_truth: {radius: 3}}"), ctx),
                    "dataset amstertime: ground_truth", "unknown option 'radius'", "check_stems");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{extends: amstertime, adapter: magic}"), ctx), "adapter 'magic' is unknown",
                    "vg", "baidu", "revisitop");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{extends: amstertime, q_images: older}"), ctx), "dataset amstertime q_images",
                    "older", "does not exist");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{extends: amstertime, queries_without_positives: none}"), ctx),
                    "queries_without_positives 'none'", "skip or all");
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("amstertime"), Ctx("")), "root 'AmsterTime' is relative",
                    "--data-root or $VPRBENCH_DATA");
  EXPECT_THROW_WITH(LoadDataset(YAML::Node("msls_cph"), Ctx("")), "npy_dir: ${data_root}/msls_npy_files",
                    "no data root is set");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{extends: amstertime, image_size: [256]}"), ctx), "image_size",
                    "[width, height]");
  EXPECT_THROW_WITH(LoadDataset(Yaml("{name: x, adapter: vg}"), ctx), "adapter 'vg' needs the database images",
                    "db_images: not set");
}

}  // namespace
}  // namespace vpr
