#include "experiment/config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "search/index.h"
#include "test_support.h"

namespace vpr {
namespace {

TEST(PipelineConfig, DefaultsAreTheReleasedCode) {
  const PipelineConfig c;
  EXPECT_EQ(c.CanonicalString(),
            "dinov2_vitg14|regions=sam|order=3|small=code|agg=vlad-hard|vocab=domain|iou=1|"
            "pca=1024:w:fit:s42:m50000:auto:q10:o-1:x8000:float64|index=flat:k200|rank=simw:global:50:numpy|top=10|"
            "recall=auto:1,5,10|junk=remove:easy-miss");
  // The descriptor key leaves the IoU filter out (the database is stored unfiltered).
  EXPECT_EQ(c.DescriptorKey(),
            "dinov2_vitg14|regions=sam|order=3|small=code|agg=vlad-hard|vocab=domain|"
            "pca=1024:w:fit:s42:m50000:auto:q10:o-1:x8000:float64");
  EXPECT_EQ(c.PcaKey(), "dinov2_vitg14|regions=sam|order=3|small=code|agg=vlad-hard|vocab=domain|"
                        "pcafit=1024:w:fit:s42:m50000:auto:q10:o-1:x8000");
  EXPECT_EQ(c, PipelineConfig::Defaults(RegionSourceKind::kSam));
}

// Configurations touching every field (and the variants' dependent fields).
std::vector<PipelineConfig> Cases() {
  std::vector<PipelineConfig> cases(15);
  cases[1].regions.order = 0;
  cases[1].pca.enabled = false;
  cases[1].ranking.method = RankMethod::kMaxSeg;
  cases[1].eval.queries_without_positives = QueriesWithoutPositives::kAll;
  cases[1].eval.junk = JunkRule::kMiss;
  cases[1].eval.easy_in_hard = EasyInHard::kJunk;
  cases[2].vocabulary = "/data/vocab/c_centers.pt";
  cases[2].pca.model = "pitts30k_r_fitted_pca_model_order3.pkl";
  cases[2].pca.precision = PcaPrecision::kFloat32;
  cases[2].pca.fit.whiten = false;
  cases[2].regions.small_image_rule = SmallImageRule::kCorrected;
  cases[3] = PipelineConfig::Defaults(RegionSourceKind::kGlobal);
  cases[3].ranking.normalization = SimNormalization::kQuery;
  cases[3].ranking.segments_per_query = 20;
  cases[3].ranking.ties = TieOrder::kIndex;
  cases[3].index.spec = "flann-kdtree:4:256";
  cases[3].index.search_k = 100;
  cases[3].eval.recall_at = {1, 2, 3, 4, 5};
  cases[4].pca.fit.seed = 7;
  cases[4].pca.max_samples = 1000;
  cases[4].pca.fit.solver = PcaSolver::kRandomized;
  cases[4].pca.fit.power_iterations = 4;
  cases[4].pca.fit.oversamples = 12;
  cases[4].pca.fit.exact_max_dim = 100;
  cases[4].pca.fit.n_components = 32;
  cases[4].pca.factorised = false;  // token `direct`
  cases[4].backbone = "dinov2_vitb14_nv";
  cases[4].ranking.top_k = 25;
  cases[5].regions.source = RegionSourceKind::kObject;
  cases[5].regions.object_query = ObjectQuery::kSegmentToGlobal;
  cases[5].regions.order = 1;
  cases[6].aggregation.method = Aggregation::kSap;  // no vocabulary: `vocab=-`
  cases[7].aggregation.method = Aggregation::kVladSoft;
  cases[7].aggregation.temperature = 0.05;
  cases[7].aggregation.soft_definition = SoftVladDefinition::kNetVlad;
  cases[8].aggregation.method = Aggregation::kGem;
  cases[8].aggregation.p = 4.5;
  cases[8].aggregation.gem_negatives = GemNegatives::kClamp;
  cases[8].pca.factorised = false;  // vlad-hard only: normalised back to the default
  cases[9] = PipelineConfig::Defaults(RegionSourceKind::kPatches);
  cases[9].regions.patch_size = 16;
  cases[9].regions.order = 1;
  cases[10] = PipelineConfig::Defaults(RegionSourceKind::kLocal);
  cases[10].regions.count = 5;
  cases[10].regions.seed = 3;
  cases[10].aggregation.method = Aggregation::kSapMask;
  cases[10].regions.count = std::nullopt;
  cases[10].aggregation.method = Aggregation::kSap;
  cases[11].vocabulary = "build-domain";
  cases[11].vocabulary_options.domain = {"baidu", "pitts30k@4"};
  cases[11].vocabulary_options.clusters = 16;
  cases[11].vocabulary_options.iterations = 20;
  cases[11].vocabulary_options.max_samples = 5000;
  cases[11].vocabulary_options.seed = 3;
  cases[12] = PipelineConfig::Defaults(RegionSourceKind::kPrecomputed);
  cases[12].regions.descriptors = "salad.h5";
  cases[13].regions.query_crop = true;
  cases[13].iou_filter.psi = 0.4;
  cases[14].aggregation.method = Aggregation::kSap;
  cases[14].aggregation.nearest_grid = true;
  cases[14].regions.order = 1;
  return cases;
}

TEST(PipelineConfig, CanonicalStringRoundTripsExactly) {
  for (const auto& c : Cases()) {
    c.Check();
    const std::string s = c.CanonicalString();
    SCOPED_TRACE(s);
    const PipelineConfig back = PipelineConfig::FromCanonicalString(s);
    EXPECT_EQ(back, c.Normalized());
    EXPECT_EQ(back.CanonicalString(), s);
  }
}

TEST(PipelineConfig, YamlRoundTripsExactly) {
  for (const auto& c : Cases()) {
    SCOPED_TRACE(c.CanonicalString());
    EXPECT_EQ(PipelineConfig::FromYaml(c.ToYaml()), c);
    // The JSON "options" of a result carry the same keys and values.
    EXPECT_EQ(PipelineConfig::FromYaml(YAML::Load(c.ToJson().dump())), c);
  }
}

TEST(PipelineConfig, FieldsLeftOutOfTheStringDoNotChangeIt) {
  PipelineConfig a;
  a.pca.enabled = false;
  PipelineConfig b = a;
  b.pca.fit.n_components = 32;  // irrelevant without PCA
  b.aggregation.p = 5;          // irrelevant unless gem
  b.regions.patch_size = 64;    // irrelevant unless patches
  EXPECT_NE(a, b);
  EXPECT_EQ(a.CanonicalString(), b.CanonicalString());
  EXPECT_EQ(b.Normalized(), a);
}

// Every field of the table: a non-default value changes the struct, survives YAML, and (when the field
// applies) changes the canonical string; every key is documented in docs/config.md.
TEST(PipelineConfig, FieldTableCoversEveryKey) {
  std::ifstream doc(std::string(VPRBENCH_TEST_DATA_DIR) + "/../../docs/config.md");
  std::stringstream text;
  text << doc.rdbuf();
  ASSERT_FALSE(text.str().empty());
  std::set<std::string> keys;
  for (const ConfigField& f : ConfigFields()) {
    SCOPED_TRACE(f.key);
    EXPECT_TRUE(keys.insert(f.key).second) << "duplicate key";
    EXPECT_NE(text.str().find("`" + f.key + "`"), std::string::npos) << "not in docs/config.md";
    EXPECT_FALSE(f.meaning.empty());
    // The default value, read back through the field's own text, is the default.
    PipelineConfig c;
    f.parse_text(c, f.text(c));
    EXPECT_TRUE(f.equal(c, PipelineConfig()));
  }
  // Changing any one case's field away from the default is seen by ==, the YAML and the JSON.
  const PipelineConfig d;
  for (const auto& c : Cases())
    for (const ConfigField& f : ConfigFields())
      if (!f.equal(c, d)) {
        PipelineConfig one = d;
        YAML::Node n;
        n = f.to_yaml(c);
        f.from_yaml(one, n);
        EXPECT_NE(one, d) << f.key;
        EXPECT_NE(f.to_json(one), f.to_json(d)) << f.key;
      }
}

TEST(PipelineConfig, DependentDefaultsLiveInTheStruct) {
  const PipelineConfig g = PipelineConfig::Defaults(RegionSourceKind::kGlobal);
  EXPECT_EQ(g.regions.order, 0);
  EXPECT_FALSE(g.pca.enabled);
  EXPECT_EQ(PipelineConfig::FromYaml(YAML::Load("regions: {source: global}")), g);
  // An explicit key wins over the dependent default.
  EXPECT_TRUE(PipelineConfig::FromYaml(YAML::Load("regions: {source: global}\npca: {enabled: true}")).pca.enabled);
  // The canonical string of the global baseline restores the same defaults.
  EXPECT_EQ(PipelineConfig::FromCanonicalString(g.CanonicalString()), g);
  EXPECT_EQ(PipelineConfig::Defaults(RegionSourceKind::kPatches).regions.order, 0);
  EXPECT_TRUE(PipelineConfig::Defaults(RegionSourceKind::kPatches).pca.enabled);
}

TEST(PipelineConfig, YamlErrorsNameKeyAndValue) {
  const YAML::Node n = YAML::Load(R"(
backbone: dinov2_vitb14_nv
vocabulary: map
regions: {order: 1}
pca: {components: 32, precision: float64}
ranking: {method: count, ties: index}
eval: {recall_at: [1, 5]}
)");
  const PipelineConfig c = PipelineConfig::FromYaml(n);
  EXPECT_EQ(c.backbone, "dinov2_vitb14_nv");
  EXPECT_EQ(c.regions.order, 1);
  EXPECT_EQ(c.pca.fit.n_components, 32);
  EXPECT_EQ(c.ranking.ties, TieOrder::kIndex);
  EXPECT_EQ(PipelineConfig::FromYaml(YAML::Load("pca: false")).pca.enabled, false);
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("regions: {ordr: 2}")), "regions.ordr", "unknown key",
                    "patch_size");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("aggregation_options: {q: 2}")), "aggregation_options.q",
                    "temperature");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("regions: {order: two}")), "regions.order", "two");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("pca: {solver: lapack}")), "pca.solver", "lapack");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("ranking: {method: borda}")), "ranking.method", "borda",
                    "maxsim");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("ranking: {segments_per_query: 300}")), "300", "search_k");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("iou_filter: {psi: 1.5}")), "iou_filter.psi", "1.5");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("regions: 3")), "regions", "expected a mapping");
  EXPECT_THROW_WITH(PipelineConfig::FromCanonicalString("dinov2_vitg14|vocab=domain"), "2 fields");
  EXPECT_THROW_WITH(PipelineConfig::FromCanonicalString(
                        PipelineConfig().CanonicalString().replace(0, 13, "dinov2_vitg14:extra")),
                    "backbone", "2 values");
}

// The spec is checked at the dimension the index will see: ivf-pq's M must divide the PCA's components (the
// check once ran at d = 8 and refused every M > 8, e.g. issue 8's ivf-pq:1024:64:8:64:200 at d = 1024).
TEST(PipelineConfig, IndexSpecIsCheckedAtThePcaDimension) {
  if (!HaveFaiss()) GTEST_SKIP() << "no faiss in this build";
  PipelineConfig c;
  c.pca.fit.n_components = 1024;
  c.index.spec = "ivf-pq:1024:64:8:64:200";
  EXPECT_NO_THROW(c.Check());
  c.pca.fit.n_components = 1000;
  EXPECT_THROW_WITH(c.Check(), "index.spec", "M = 64", "dimension 1000");
  c.pca.model = "pca.pkl";  // the dimension is the model's, unknown until it is read: only the dimension-free checks
  EXPECT_NO_THROW(c.Check());
  c.pca.model.clear();
  c.pca.enabled = false;
  EXPECT_NO_THROW(c.Check());
  c.index.spec = "ivf-pq:1024:x:8:64:200";
  EXPECT_THROW_WITH(c.Check(), "index.spec", "M must be a positive integer", "'x'");
  c.index.spec = "ivf-pq:1024:64:8:2000:200";
  EXPECT_THROW_WITH(c.Check(), "index.spec", "NPROBE = 2000 exceeds NLIST = 1024");
}

TEST(PipelineConfig, KeysSeparateDescriptorsFromRetrieval) {
  PipelineConfig a, b;
  b.ranking.method = RankMethod::kMaxSeg;
  b.eval.recall_at = {1};
  b.eval.junk = JunkRule::kMiss;
  EXPECT_EQ(a.DescriptorKey(), b.DescriptorKey());
  EXPECT_NE(a.CanonicalString(), b.CanonicalString());
  b.regions.order = 2;
  EXPECT_NE(a.DescriptorKey(), b.DescriptorKey());
  // The PCA transform's precision and the IoU filter do not change the fit.
  PipelineConfig p = a;
  p.pca.precision = PcaPrecision::kFloat32;
  EXPECT_EQ(a.PcaKey(), p.PcaKey());
  EXPECT_NE(a.DescriptorKey(), p.DescriptorKey());
  // The IoU filter selects database rows after describing: psi changes the cell, not the descriptors.
  PipelineConfig i = a;
  i.iou_filter.psi = 0.4;
  EXPECT_EQ(a.DescriptorKey(), i.DescriptorKey());
  EXPECT_EQ(a.PcaKey(), i.PcaKey());
  EXPECT_NE(a.CanonicalString(), i.CanonicalString());
  // The query crop and SAP's nearest grid rule change the descriptors.
  PipelineConfig q = a;
  q.regions.query_crop = true;
  EXPECT_NE(a.DescriptorKey(), q.DescriptorKey());
  EXPECT_NE(q.CanonicalString().find("regions=sam:crop|"), std::string::npos) << q.CanonicalString();
  PipelineConfig n = a, sap = a;
  sap.aggregation.method = Aggregation::kSap;
  n.aggregation.method = Aggregation::kSap;
  n.aggregation.nearest_grid = true;
  EXPECT_NE(sap.DescriptorKey(), n.DescriptorKey());
  EXPECT_NE(n.CanonicalString().find("agg=sap:nearest|"), std::string::npos) << n.CanonicalString();
  // Options that need another source or aggregation are refused.
  PipelineConfig bad = PipelineConfig::Defaults(RegionSourceKind::kPatches);
  bad.regions.query_crop = true;
  EXPECT_THROW_WITH(bad.Check(), "regions.query_crop", "regions.source = sam");
  PipelineConfig bad2 = a;
  bad2.aggregation.nearest_grid = true;
  EXPECT_THROW_WITH(bad2.Check(), "aggregation_options.nearest_grid", "aggregation = sap");
}

TEST(PipelineConfig, HelpShowsTheStructDefaults) {
  const std::string h = ConfigKeysHelp();
  EXPECT_NE(h.find("regions.order"), std::string::npos);
  EXPECT_NE(h.find("50000"), std::string::npos);
  EXPECT_NE(h.find("1,5,10"), std::string::npos);
}

}  // namespace
}  // namespace vpr
