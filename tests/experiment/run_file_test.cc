// Run configuration files: variants deep-merged into the base, one JSON result per cell, finished cells not
// recomputed, --set overrides, clear errors for unknown keys.
#include "experiment/run_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "synth/synth.h"
#include "test_support.h"

namespace vpr {
namespace {

const fs::path& SynthTiny() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("vprbench-runfile-" + std::to_string(::getpid()));
    synth::WriteSynthDataset(synth::SynthOptions::Preset("tiny"), d);
    return d;
  }();
  return dir;
}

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
  WriteFileAtomic(dir / "exp.yaml", R"(
name: t
dataset: dataset.yaml
pipeline:
  pca: {components: 16}
  eval: {recall_at: [1, 5]}
variants:
  - label: SegVLAD o1
    regions: {order: 1}
  - label: AnyLoc
    regions: {source: global, order: 0}
    pca: {enabled: false}
)");
  RunFileOptions o;
  o.config = (dir / "exp.yaml").string();
  o.data_root = SynthTiny().string();
  o.out = (dir / "results").string();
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
}

}  // namespace
}  // namespace vpr
