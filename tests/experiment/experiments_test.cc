// Every file in experiments/ (CI's regression gate): `plan` expands it without data, its stand-in runs end to
// end, its report (tables and plots) renders, and `check` passes against results/baselines/<experiment>/.
// A deliberately worse configuration fails the gate with a readable diff.
// VPRBENCH_UPDATE_BASELINES=1 rewrites the baselines instead of comparing (after an intended change).
#include <gtest/gtest.h>

#include <cstdlib>

#include "experiment/runner.h"
#include "report/experiment_report.h"
#include "report/gate.h"
#include "test_support.h"
#include "util/natsort.h"

#ifndef VPRBENCH_TEST_STANDIN_DIR
#define VPRBENCH_TEST_STANDIN_DIR ""
#endif

namespace vpr {
namespace {

std::vector<std::string> ExperimentFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(ProjectSourceDir() / "experiments"))
    if (e.path().extension() == ".yaml") files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) { return NaturalLess(a, b); });
  return files;
}

fs::path StandInDir() {
  const std::string d = VPRBENCH_TEST_STANDIN_DIR;
  return d.empty() ? test::ProcessTempRoot() / "stand-in-worlds" : fs::path(d);
}

ExperimentRunOptions StandIn(const fs::path& out) {
  ExperimentRunOptions o;
  o.stand_in = true;
  o.stand_in_dir = StandInDir().string();
  o.out = out.string();
  o.threads = 1;  // ctest runs two of these side by side
  return o;
}

class PaperExperiment : public ::testing::TestWithParam<std::string> {};

TEST_P(PaperExperiment, PlansRunsOnItsStandInRendersAndPassesTheGate) {
  const fs::path file = ProjectSourceDir() / "experiments" / GetParam();
  const fs::path tmp = test::TempDir();
  ExperimentRunOptions real;
  real.data_root = (tmp / "no-data").string();
  real.out = (tmp / "real").string();
  fs::create_directories(real.data_root);
  const ExperimentPlan planned = PlanExperiment(file, real);
  ASSERT_FALSE(planned.cells.empty());
  EXPECT_FALSE(planned.missing.empty());  // no data here: listed, not an error
  if (!IsExperimentFile(file)) return;     // a run file (docs/config.md): planned only, its dataset is a file

  const ExperimentRunOptions o = StandIn(tmp / "out");
  const ExperimentPlan plan = PlanExperiment(file, o);
  for (const auto& u : plan.unavailable) std::printf("not available in this build: %s: %s\n", u.label.c_str(), u.reason.c_str());
  if (plan.cells.empty()) GTEST_SKIP() << "no cell of this experiment runs in this build yet";
  const ExperimentRunSummary s = RunExperiment(plan, o);
  ASSERT_EQ(s.results.size(), plan.cells.size());
  for (const auto& r : s.results) EXPECT_TRUE(r["stand_in"].get<bool>());
  const auto files = report::WriteExperimentReport(plan, s.results, tmp / "out" / "report");
  ASSERT_EQ(files.tables.size(), 3u);
  for (const auto& t : files.tables) EXPECT_TRUE(fs::exists(t)) << t;
  EXPECT_NE(files.markdown.find("Stand-in numbers"), std::string::npos);
  EXPECT_NE(ReadFile(files.tables[1]).find("STAND-IN"), std::string::npos);  // the LaTeX caption
  EXPECT_EQ(files.plots.empty(), plan.experiment->report.plots.empty());

  const fs::path baselines = ProjectSourceDir() / "results" / "baselines" / plan.experiment->name;
  const char* update = std::getenv("VPRBENCH_UPDATE_BASELINES");
  if (update && std::string(update) == "1") {
    report::UpdateBaselines(plan, s.results, baselines);
    return;
  }
  ASSERT_TRUE(fs::is_directory(baselines)) << baselines << " is missing: run with VPRBENCH_UPDATE_BASELINES=1";
  const report::GateOutcome g = report::CompareWithBaselines(plan, s.results, baselines, plan.experiment->tolerance);
  EXPECT_FALSE(g.failed()) << g.Table();
  EXPECT_GT(g.compared, 0u);
}

INSTANTIATE_TEST_SUITE_P(Experiments, PaperExperiment, ::testing::ValuesIn(ExperimentFiles()),
                         [](const auto& info) {
                           std::string n = fs::path(info.param).stem().string();
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

// Only the top match of each query segment votes and only 1 match is searched: recall drops, the gate
// fails with exit status 1 semantics (failed()) and names the dropped metrics.
TEST(RegressionGate, FailsOnADeliberatelyWorseConfiguration) {
  const fs::path file = ProjectSourceDir() / "experiments" / "quickstart.yaml";
  const fs::path tmp = test::TempDir();
  ExperimentRunOptions o = StandIn(tmp / "out");
  o.overrides = {"ranking.segments_per_query=1", "index.search_k=1"};
  o.only = {"SegVLAD o0", "SegVLAD o1"};
  const ExperimentPlan plan = PlanExperiment(file, o);
  const ExperimentRunSummary s = RunExperiment(plan, o);
  const fs::path baselines = ProjectSourceDir() / "results" / "baselines" / "quickstart";
  const report::GateOutcome g = report::CompareWithBaselines(plan, s.results, baselines, 0.0);
  EXPECT_TRUE(g.failed());
  EXPECT_GT(g.dropped, 0u);
  const std::string table = g.Table();
  EXPECT_NE(table.find("**DROP**"), std::string::npos) << table;
  EXPECT_NE(table.find("config changed"), std::string::npos) << table;
  EXPECT_NE(table.find("FAILED"), std::string::npos) << table;
  // The cells left out of this run are reported as missing, which fails the gate too.
  EXPECT_GT(g.missing, 0u);
}

}  // namespace
}  // namespace vpr
