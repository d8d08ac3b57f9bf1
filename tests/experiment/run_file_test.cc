// Run configuration files: variants deep-merged into the base, one JSON result per cell, finished cells not
// recomputed, --set overrides, clear errors for unknown keys.
#include "experiment/run_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "experiment/config.h"
#include "test_support.h"
#include "tiny_world.h"

namespace vpr {
namespace {

const fs::path& SynthTiny() { return test::TinyWorld("synth-tiny"); }

TEST(MergeYaml, DeepMergesMapsAndReplacesScalars) {
  const YAML::Node m = MergeYaml(YAML::Load("{regions: {order: 3, source: sam}, pca: {components: 32}}"),
                                 YAML::Load("{regions: {order: 0}, pca: false}"));
  EXPECT_EQ(m["regions"]["order"].as<int>(), 0);
  EXPECT_EQ(m["regions"]["source"].as<std::string>(), "sam");
  EXPECT_FALSE(m["pca"].as<bool>());
  const YAML::Node o = ParseOverride("ranking.segments_per_query=20");
  EXPECT_EQ(o["ranking"]["segments_per_query"].as<int>(), 20);
  EXPECT_THROW_WITH(ParseOverride("order"), "KEY=VALUE");
  EXPECT_EQ(Slug("SegVLAD o3 (no PCA)"), "segvlad_o3_no_pca");
}

TEST(RunConfigFile, VariantsResultsAndResume) {
  const fs::path dir = test::TempDir();
  const fs::path config = test::WriteTinyRunFile(dir / "exp.yaml", "t", R"(  - label: SegVLAD o1
    regions: {order: 1}
  - label: AnyLoc
    regions: {source: global, order: 0}
    pca: {enabled: false}
)");
  RunFileOptions o = test::TinyRunOptions(config, SynthTiny(), dir / "results");
  const RunFileSummary first = RunConfigFile(o);
  ASSERT_EQ(first.cells.size(), 2u);
  EXPECT_EQ(first.cells[0].label, "SegVLAD o1");
  EXPECT_TRUE(fs::exists(dir / "results" / "segvlad_o1.json"));
  EXPECT_EQ(first.cells[1].result["options"]["regions"]["source"], "global");
  EXPECT_EQ(first.cells[0].result["options"]["pca"]["components"], 16);
  EXPECT_NE(first.table.find("| SegVLAD o1 |"), std::string::npos) << first.table;
  EXPECT_NE(first.table.find("R@5"), std::string::npos) << first.table;
  EXPECT_FALSE(first.cells[0].reused);
  // Second run: both cells exist with the same configuration string, nothing is recomputed.
  const RunFileSummary second = RunConfigFile(o);
  EXPECT_TRUE(second.cells[0].reused && second.cells[1].reused);
  EXPECT_EQ(second.cells[0].result["recall"], first.cells[0].result["recall"]);
  // An override changes the configuration string, so that cell runs again.
  o.overrides = {"ranking.method=maxseg"};
  o.only = {"SegVLAD o1"};
  const RunFileSummary third = RunConfigFile(o);
  ASSERT_EQ(third.cells.size(), 1u);
  EXPECT_FALSE(third.cells[0].reused);
  EXPECT_NE(third.cells[0].result["config"], first.cells[0].result["config"]);
}

TEST(RunConfigFile, ResultsAreReusedOnlyForTheSameData) {
  const fs::path dir = test::TempDir();
  const std::string config = "name: t\ndataset: DS\npipeline:\n  regions: {order: 0}\n  pca: {enabled: false}\n";
  auto write = [&](const std::string& ds) {
    std::string c = config;
    c.replace(c.find("DS"), 2, ds);
    WriteFileAtomic(dir / "exp.yaml", c);
  };
  // The same synthetic data under another descriptor whose ground truth uses a 10 m radius.
  std::string desc = ReadFile(SynthTiny() / "dataset.yaml");
  const std::string root_line = "root: \".\"", radius = "radius: 25";
  desc.replace(desc.find(root_line), root_line.size(), "root: \"" + SynthTiny().string() + "\"");
  desc.replace(desc.find(radius), radius.size(), "radius: 10");
  WriteFileAtomic(dir / "radius10.yaml", desc);
  RunFileOptions o = test::TinyRunOptions(dir / "exp.yaml", SynthTiny(), dir / "results");
  write("dataset.yaml");
  const RunFileSummary a = RunConfigFile(o);
  write((dir / "radius10.yaml").string());
  const RunFileSummary b = RunConfigFile(o);
  EXPECT_FALSE(b.cells[0].reused) << "a result for another ground truth was reused";
  EXPECT_NE(a.cells[0].result["run_id"], b.cells[0].result["run_id"]);
  EXPECT_EQ(b.cells[0].result["dataset"]["ground_truth"]["radius"], 10);
  // The search time is reported also when the search results come from the artefacts.
  EXPECT_GT(b.cells[0].result["retrieval_ms_per_query"].get<double>(), 0.0);
  EXPECT_TRUE(b.cells[0].result["time_s"].contains("search_reused"));
}

TEST(RunConfigFile, GlobalBaselineDefaultsToNoPcaAndNoOrder) {
  const PipelineConfig c = PipelineConfig::FromYaml(YAML::Load("regions: {source: global}"));
  EXPECT_FALSE(c.pca.enabled);
  EXPECT_EQ(c.regions.order, 0);
  EXPECT_THROW_WITH(PipelineConfig::FromYaml(YAML::Load("regions: {source: global, order: 2}")), "regions.order",
                    "global");
}

TEST(RunConfigFile, ErrorsNameTheFileAndKey) {
  const fs::path dir = test::TempDir();
  WriteFileAtomic(dir / "bad.yaml", "dataset: dataset.yaml\npipelin: {}\n");
  RunFileOptions o;
  o.config = (dir / "bad.yaml").string();
  o.data_root = SynthTiny().string();
  EXPECT_THROW_WITH(RunConfigFile(o), "bad.yaml", "pipelin");
  WriteFileAtomic(dir / "bad2.yaml", "dataset: dataset.yaml\nvariants:\n  - label: x\n    regions: {ordr: 1}\n");
  o.config = (dir / "bad2.yaml").string();
  EXPECT_THROW_WITH(RunConfigFile(o), "bad2.yaml", "variant 'x'", "regions.ordr");
  WriteFileAtomic(dir / "dup.yaml", "dataset: dataset.yaml\nvariants:\n  - {label: o3 PCA}\n  - {label: o3 + PCA}\n");
  o.config = (dir / "dup.yaml").string();
  EXPECT_THROW_WITH(RunConfigFile(o), "o3 PCA", "o3 + PCA", "o3_pca.json");
  WriteFileAtomic(dir / "ok.yaml", "dataset: dataset.yaml\nvariants:\n  - {label: a}\n");
  o.config = (dir / "ok.yaml").string();
  o.only = {"b"};
  EXPECT_THROW_WITH(RunConfigFile(o), "--only 'b'", "labels: a");
}

}  // namespace
}  // namespace vpr
