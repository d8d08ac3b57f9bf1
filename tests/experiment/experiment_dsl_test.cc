// The experiment DSL: cartesian sweeps, zipped groups, include/exclude rules, per-dataset overrides, method
// rows, label templates, and errors naming the file, the line and the closest known key.
#include "experiment/experiment.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

fs::path Write(const std::string& text) {
  const fs::path p = test::TempDir() / "exp.yaml";
  WriteFileAtomic(p, text);
  return p;
}

std::vector<ExperimentCell> Expand(const std::string& text, const Experiment** keep = nullptr) {
  static std::vector<std::unique_ptr<Experiment>> alive;  // cells point into their experiment
  alive.push_back(std::make_unique<Experiment>(LoadExperiment(Write(text))));
  if (keep) *keep = alive.back().get();
  return ExpandExperiment(*alive.back());
}

TEST(ExperimentDsl, CartesianProductZipIncludeExclude) {
  const auto cells = Expand(R"(
datasets: [pitts30k, {dataset: baidu, pipeline: {pca: {components: 16}}}]
base: {pca: {components: 32}}
methods:
  - {name: A, ranking: {method: maxseg}}
  - {name: B}
sweep:
  regions.order: [0, 1]
zip:
  - {index.search_k: [100, 200], ranking.segments_per_query: [10, 20]}
exclude:
  - {method: B, regions.order: 0}
include:
  - {label: Global, regions.source: global}
)");
  // per dataset: A 2x2 + B 1x2 + include = 7
  ASSERT_EQ(cells.size(), 14u);
  EXPECT_EQ(cells[0].label, "A order=0 search_k=100 segments_per_query=10");
  EXPECT_EQ(cells[0].Value("ranking.method"), "maxseg");
  EXPECT_NE(cells[0].canonical.find("maxseg"), std::string::npos);
  EXPECT_EQ(cells[1].Value("index.search_k"), "200");
  EXPECT_EQ(cells[1].Value("ranking.segments_per_query"), "20");  // zipped: advances with search_k
  EXPECT_EQ(cells[2].config.regions.order, 1);
  EXPECT_EQ(cells[4].method, "B");
  EXPECT_EQ(cells[4].config.regions.order, 1);  // B order 0 excluded
  EXPECT_EQ(cells[6].label, "Global");
  EXPECT_EQ(cells[6].Value("regions.source"), "global");
  EXPECT_NE(cells[6].canonical.find("regions=global"), std::string::npos);
  EXPECT_EQ(cells[0].Value("pca.components"), "32");
  EXPECT_EQ(cells[7].Value("pca.components"), "16");  // the baidu override
  EXPECT_NE(cells[0].canonical, cells[7].canonical);
  EXPECT_EQ(cells[7].dataset->name, "baidu");
  EXPECT_EQ(cells[7].result, fs::path("baidu") / "a_order_0_search_k_100_segments_per_query_10.json");
}

TEST(ExperimentDsl, DatasetAxesLabelsAndPaperKeys) {
  const Experiment* e = nullptr;
  const auto cells = Expand(R"(
paper: results/paper/table5_order_aggregation.yaml
datasets: [{dataset: 17places, paper: 17Places}]
methods: [{name: SegVLAD, paper: SegVLAD}]
sweep: {dataset.ground_truth.window: [1, 5]}
label: "{method} r={dataset.ground_truth.window}"
report: {rows: dataset.ground_truth.window, group: method, setting: "r={dataset.ground_truth.window}"}
)", &e);
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[1].label, "SegVLAD r=5");
  EXPECT_EQ(cells[1].descriptor["extends"].as<std::string>(), "17places");
  EXPECT_EQ(cells[1].descriptor["ground_truth"]["window"].as<int>(), 5);
  EXPECT_EQ(cells[1].row, "5");
  EXPECT_EQ(cells[1].group, "SegVLAD");
  EXPECT_EQ(cells[1].paper_setting, "r=5");
  EXPECT_EQ(cells[0].canonical, cells[1].canonical);  // an evaluation-only sweep
  EXPECT_EQ(e->paper, "results/paper/table5_order_aggregation.yaml");
}

TEST(ExperimentDsl, ErrorsNameFileLineAndSuggestion) {
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nbase:\n  regions: {ordr: 2}\n"), "exp.yaml:3:",
                    "unknown pipeline key 'regions.ordr'", "did you mean 'regions.order'?");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nsweeps: {regions.order: [1]}\n"), "exp.yaml:2:", "unknown key 'sweeps'",
                    "did you mean 'sweep'?");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nsweep:\n  regions.order: [1, -4]\n"), "exp.yaml:3:", "order");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nsweep:\n  rankng.method: [simw]\n"), "exp.yaml:3:",
                    "did you mean 'ranking.method'?");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nzip:\n  - {regions.order: [0, 1], index.search_k: [100]}\n"),
                    "exp.yaml:3:", "equal length");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nmethods: [{name: A}]\nexclude: [{method: B}]\n"), "exp.yaml:3:",
                    "method 'B'");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nreport: {rows: regions.ordr}\n"), "report key 'regions.ordr'");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nsweep: {regions.order: [1, 1]}\n"), "would both write");
  EXPECT_THROW_WITH(Expand("datasets: [pitts30k]\nreport: {plots: [{kind: storag}]}\n"), "did you mean 'storage'?");
  EXPECT_EQ(ClosestMatch("pits30k", {"pitts30k", "baidu"}), "pitts30k");
  EXPECT_EQ(ClosestMatch("zzzzzz", {"pitts30k", "baidu"}), "");
}

TEST(ExperimentDsl, RunFilesAreNotExperiments) {
  EXPECT_FALSE(IsExperimentDocument(YAML::Load("{dataset: x, variants: []}")));
  EXPECT_TRUE(IsExperimentDocument(YAML::Load("{datasets: [x]}")));
}

}  // namespace
}  // namespace vpr
