#include "experiment/config.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

TEST(PipelineConfig, DefaultsAreTheReleasedCode) {
  const PipelineConfig c;
  EXPECT_EQ(c.CanonicalString(),
            "dinov2_vitg14|vocab=domain|regions=sam|order=3|small=code|agg=vlad-hard|pca=1024w:fit:s42:m50000:auto:f64|"
            "index=flat:k200|rank=simw:global:50:numpy|top=10|recall=auto:1,5,10");
}

TEST(PipelineConfig, CanonicalStringRoundTrips) {
  std::vector<PipelineConfig> cases(4);
  cases[1].regions.order = 0;
  cases[1].pca.enabled = false;
  cases[1].ranking.method = "maxseg";
  cases[1].eval.queries_without_positives = "all";
  cases[2].vocabulary = "/data/vocab/c_centers.pt";
  cases[2].pca.model = "pitts30k_r_fitted_pca_model_order3.pkl";
  cases[2].pca.precision = "float64";
  cases[2].pca.whiten = false;
  cases[2].regions.small_image_rule = "corrected";
  cases[3].regions.source = "global";
  cases[3].regions.order = 0;
  cases[3].ranking.normalization = "query";
  cases[3].ranking.segments_per_query = 20;
  cases[3].index.spec = "flann-kdtree:4:256";
  cases[3].index.search_k = 100;
  cases[3].eval.recall_at = {1, 2, 3, 4, 5};
  for (const auto& c : cases) {
    const std::string s = c.CanonicalString();
    const PipelineConfig back = PipelineConfig::FromCanonicalString(s);
    EXPECT_EQ(back.CanonicalString(), s);
    EXPECT_EQ(back.pca.model, c.pca.model);
    EXPECT_EQ(back.vocabulary, c.vocabulary);
    EXPECT_EQ(back.eval.recall_at, c.eval.recall_at);
  }
}

TEST(PipelineConfig, YamlRoundTripsAndRejectsUnknownKeys) {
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
  EXPECT_EQ(c.pca.components, 32);
  EXPECT_EQ(c.ranking.ties, "index");
  EXPECT_EQ(PipelineConfig::FromYaml(c.ToYaml()).CanonicalString(), c.CanonicalString());
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("regions: {ordr: 2}")), "regions.ordr", "unknown key");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("regions: {order: two}")), "regions.order", "two");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("pca: {solver: lapack}")), "pca.solver", "lapack");
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("ranking: {segments_per_query: 300}")), "300", "search_k");
  EXPECT_THROW_WITH(PipelineConfig::FromCanonicalString("dinov2_vitg14|vocab=domain"), "2 fields");
}

TEST(PipelineConfig, KeysSeparateDescriptorsFromRetrieval) {
  PipelineConfig a, b;
  b.ranking.method = "maxseg";
  b.eval.recall_at = {1};
  EXPECT_EQ(a.DescriptorKey(), b.DescriptorKey());
  EXPECT_NE(a.CanonicalString(), b.CanonicalString());
  b.regions.order = 2;
  EXPECT_NE(a.DescriptorKey(), b.DescriptorKey());
}

}  // namespace
}  // namespace vpr
