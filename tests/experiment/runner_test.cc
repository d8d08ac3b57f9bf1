// The experiment runner on stand-in worlds: artefacts shared by the configuration prefix that affects them
// (an evaluation-side sweep computes descriptors once, a rerun computes nothing), --jobs gives the same
// results, and a run killed with SIGKILL at several points resumes to the uninterrupted run's results.
#include "experiment/runner.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "test_support.h"
#include "util/log.h"

namespace vpr {
namespace {

fs::path StandInDir() {
  static const fs::path d = test::ProcessTempRoot() / "stand-in-worlds";
  return d;
}

// TempDir() is one folder per test: experiments and outputs go into subfolders of it.
fs::path Sub(const std::string& name) {
  static std::map<std::string, fs::path> roots;
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  if (!roots.count(test)) roots[test] = test::TempDir();
  const fs::path d = roots[test] / name;
  fs::create_directories(d);
  return d;
}

fs::path WriteExperiment(const std::string& body) {
  const fs::path p = Sub("exp") / "exp.yaml";
  WriteFileAtomic(p, body);
  return p;
}

ExperimentRunOptions Options(const fs::path& out) {
  ExperimentRunOptions o;
  o.stand_in = true;
  o.stand_in_dir = StandInDir().string();
  o.out = out.string();
  o.threads = 2;
  return o;
}

// A result without the fields that may differ between an interrupted and an uninterrupted run.
nlohmann::ordered_json Normalized(nlohmann::ordered_json j) {
  for (const char* k : {"time_s", "retrieval_ms_per_query", "created_utc", "threads", "seal"}) j.erase(k);
  if (j["pca"].is_object())
    for (const char* k : {"sample_seconds", "fit_seconds", "reused", "path"}) j["pca"].erase(k);
  return j;
}

size_t DescriptorDirs(const fs::path& work, const std::string& dataset) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(work / dataset))
    if (e.is_directory() && e.path().filename().string().rfind("pca-", 0) != 0) ++n;
  return n;
}

bool KnowsKey(const std::string& key) {
  for (const auto& k : KnownPipelineKeys())
    if (k == key) return true;
  return false;
}

// psi filters the database side after the descriptors: five psi values, one descriptor computation (the
// database is stored unfiltered with its IoU tables; each cell selects its kept rows before the index).
TEST(ExperimentRunner, IouPsiSweepComputesDescriptorsOnce) {
  ASSERT_TRUE(KnowsKey("iou_filter.psi"));
  const fs::path exp = WriteExperiment(R"(
datasets: [amstertime]
methods: [{name: SegVLAD}]
sweep: {iou_filter.psi: [0.2, 0.4, 0.6, 0.8, 1.0]}
)");
  const fs::path out = Sub("out");
  const ExperimentPlan plan = PlanExperiment(exp, Options(out));
  ASSERT_TRUE(plan.unavailable.empty()) << plan.unavailable[0].reason;
  ASSERT_EQ(plan.cells.size(), 5u);
  for (const auto& c : plan.cells) {
    EXPECT_EQ(c.cell.descriptor_key, plan.cells[0].cell.descriptor_key) << c.cell.label;
    EXPECT_EQ(c.group, plan.cells[0].group) << c.cell.label;
    EXPECT_EQ(c.dirs.descriptors, plan.cells[0].dirs.descriptors) << c.cell.label;
  }
  EXPECT_NE(plan.cells[0].run_id, plan.cells[1].run_id);  // psi is still part of the cell's identity
  const ExperimentRunSummary s = RunExperiment(plan, Options(out));
  EXPECT_EQ(s.computed, 5u);
  EXPECT_EQ(DescriptorDirs(plan.work_dir, "amstertime"), 1u);
  const auto db = plan.cells[0].dirs.descriptors;
  ASSERT_TRUE(fs::exists(db));
  // One descriptor computation: one db part chain with its IoU table parts; one match file per psi.
  size_t db_parts = 0, extra_parts = 0, matches = 0;
  for (const auto& e : fs::directory_iterator(db)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("db-extra-", 0) == 0) {
      ++extra_parts;
    } else if (f.rfind("db-", 0) == 0) {
      ++db_parts;
    }
    if (f.rfind("matches-", 0) == 0 && e.path().extension() == ".bin") ++matches;
  }
  EXPECT_GE(db_parts, 1u);
  EXPECT_EQ(extra_parts, db_parts);
  EXPECT_EQ(matches, 5u);
  // No descriptor or table part was written after the first cell's result: the later cells computed none.
  auto first_result = fs::last_write_time(plan.cells[0].result_file);
  for (const auto& c : plan.cells) first_result = std::min(first_result, fs::last_write_time(c.result_file));
  for (const auto& e : fs::directory_iterator(db)) {
    if (e.path().filename().string().rfind("db-", 0) == 0) {
      EXPECT_LE(fs::last_write_time(e.path()), first_result) << e.path();
    }
  }
  // Database segments fall as psi falls (more SuperSegments filtered); psi 1 keeps all of them.
  for (size_t i = 0; i + 1 < s.results.size(); ++i)
    EXPECT_LE(s.results[i]["segments"]["database"].get<int64_t>(), s.results[i + 1]["segments"]["database"].get<int64_t>());
  EXPECT_LT(s.results[0]["segments"]["database"].get<int64_t>(), s.results[4]["segments"]["database"].get<int64_t>());
  EXPECT_EQ(s.results[4]["segments"]["database"], s.results[4]["segments"]["database_before_iou_filter"]);
  for (const auto& r : s.results)
    EXPECT_EQ(r["segments"]["database_before_iou_filter"], s.results[4]["segments"]["database"]);
}

// An evaluation/ranking sweep shares descriptors and matches; a rerun computes nothing; --jobs 2 (two forked
// workers) gives the same numbers.
TEST(ExperimentRunner, SharedArtefactsRerunAndJobs) {
  const fs::path exp = WriteExperiment(R"(
datasets: [pitts30k, 17places]
methods: [{name: SegVLAD}]
sweep:
  ranking.method: [simw, maxseg, count]
  regions.order: [0, 1]
)");
  const fs::path out = Sub("out");
  const ExperimentPlan plan = PlanExperiment(exp, Options(out));
  ASSERT_EQ(plan.cells.size(), 12u);
  EXPECT_EQ(plan.todo(), 12u);
  std::set<int> groups;
  for (const auto& c : plan.cells) groups.insert(c.group);
  EXPECT_EQ(groups.size(), 4u);  // (dataset, order)
  const ExperimentRunSummary first = RunExperiment(plan, Options(out));
  EXPECT_EQ(first.computed, 12u);
  EXPECT_EQ(DescriptorDirs(plan.work_dir, "pitts30k"), 2u);
  EXPECT_EQ(DescriptorDirs(plan.work_dir, "17places"), 2u);
  const auto mtime = fs::last_write_time(plan.cells[0].result_file);
  const ExperimentPlan again = PlanExperiment(exp, Options(out));
  EXPECT_EQ(again.todo(), 0u);
  for (const auto& c : again.cells) EXPECT_EQ(c.descriptors, "cached") << c.cell.label;
  const ExperimentRunSummary second = RunExperiment(again, Options(out));
  EXPECT_EQ(second.computed, 0u);
  EXPECT_EQ(second.reused, 12u);
  EXPECT_EQ(fs::last_write_time(plan.cells[0].result_file), mtime);

  const fs::path out2 = Sub("out2");
  ExperimentRunOptions o2 = Options(out2);
  o2.jobs = 2;
  const ExperimentRunSummary par = RunExperiment(PlanExperiment(exp, o2), o2);
  ASSERT_EQ(par.results.size(), first.results.size());
  for (size_t i = 0; i < par.results.size(); ++i) {
    EXPECT_EQ(par.results[i]["recall"], first.results[i]["recall"]) << i;
    EXPECT_EQ(par.results[i]["predictions"], first.results[i]["predictions"]) << i;
  }
}

// SIGKILL at several points (before the first artefact, after the first descriptor part, after the first
// result, mid-way), each time resuming with the same options: the final results equal an uninterrupted run's
// apart from timing fields.
TEST(ExperimentRunner, ResumesAfterSigkillWithIdenticalResults) {
  const fs::path exp = WriteExperiment(R"(
datasets: [pitts30k]
methods: [{name: SegVLAD}]
sweep:
  regions.order: [0, 2]
  ranking.method: [simw, maxseg]
include:
  - {label: AnyLoc, regions.source: global}
)");
  const fs::path ref_out = Sub("ref");
  const ExperimentRunSummary ref = RunExperiment(PlanExperiment(exp, Options(ref_out)), Options(ref_out));
  ASSERT_EQ(ref.results.size(), 5u);

  const fs::path out = Sub("out");
  const fs::path work = out / "work";
  auto count_files = [&](const std::string& ext, const fs::path& dir) {
    size_t n = 0;
    std::error_code ec;
    if (!fs::exists(dir, ec)) return n;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec))
      if (e.path().extension() == ext && e.path().string().find("/work/") == std::string::npos) ++n;
    return n;
  };
  auto count_parts = [&] {
    size_t n = 0;
    std::error_code ec;
    if (!fs::exists(work, ec)) return n;
    for (const auto& e : fs::recursive_directory_iterator(work, ec)) n += e.path().extension() == ".bin";
    return n;
  };
  // Kill conditions, checked every millisecond by the parent.
  const std::vector<std::function<bool()>> kill_when = {
      [&] { return fs::exists(work); },
      [&] { return count_parts() >= 1; },
      [&] { return count_files(".json", out / "pitts30k") >= 1; },
      [&] { return count_files(".json", out / "pitts30k") >= 4; },
  };
  int kills = 0;
  for (const auto& when : kill_when) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      SetLogLevel(LogLevel::kWarn);
      try {
        RunExperiment(PlanExperiment(exp, Options(out)), Options(out));
      } catch (...) {
        _exit(2);
      }
      _exit(0);
    }
    bool killed = false;
    for (int waited = 0; waited < 60000; ++waited) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) break;  // finished before the condition: nothing to kill
      if (when()) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        killed = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    kills += killed;
  }
  EXPECT_GE(kills, 2);  // at least the early kill points land before the run ends
  const ExperimentRunSummary resumed = RunExperiment(PlanExperiment(exp, Options(out)), Options(out));
  ASSERT_EQ(resumed.results.size(), ref.results.size());
  for (size_t i = 0; i < ref.results.size(); ++i)
    EXPECT_EQ(Normalized(resumed.results[i]).dump(), Normalized(ref.results[i]).dump()) << ref.results[i]["label"];
}

// --max-memory is checked for every cell to compute before any starts: a limit between the two cells' estimates
// refuses the whole run, naming the cell that does not fit, and writes no result; a limit above both runs both.
TEST(ExperimentRunner, MaxMemoryIsCheckedForEveryCellBeforeAnyStarts) {
  const fs::path exp = WriteExperiment(R"(
datasets: [pitts30k]
methods: [{name: SegVLAD}]
sweep:
  regions.order: [0]
include:
  - {label: AnyLoc, regions.source: global, pca.enabled: false}
)");
  const fs::path out = Sub("out");
  const ExperimentPlan plan = PlanExperiment(exp, Options(out));
  ASSERT_EQ(plan.cells.size(), 2u);
  RunOptions ro;
  ro.threads = plan.threads;  // as RunExperiment estimates them (one job)
  ro.work_dir = plan.work_dir;
  std::vector<double> peaks;
  for (const auto& c : plan.cells)
    peaks.push_back(EstimateRunMemory(plan.datasets.at(c.dataset_key), c.cell.config, plan.ctx, ro).peak());
  ASSERT_NE(peaks[0], peaks[1]);
  const size_t big = peaks[0] > peaks[1] ? 0 : 1;
  ExperimentRunOptions o = Options(out);
  o.max_memory = static_cast<long long>((peaks[0] + peaks[1]) / 2);
  const std::string who = "cell '" + plan.cells[big].cell.label + "'";
  EXPECT_THROW_WITH(RunExperiment(plan, o), who.c_str(), "would need about", "not started");
  for (const auto& c : plan.cells) EXPECT_FALSE(fs::exists(c.result_file)) << c.result_file;
  o.max_memory = static_cast<long long>(std::max(peaks[0], peaks[1]) * 2);
  EXPECT_EQ(RunExperiment(plan, o).computed, 2u);
}

TEST(ExperimentRunner, MissingDataIsListedPerDataset) {
  const fs::path exp = WriteExperiment("datasets: [pitts30k, baidu]\n");
  ExperimentRunOptions o;
  o.data_root = Sub("empty").string();
  o.out = Sub("out").string();
  const ExperimentPlan plan = PlanExperiment(exp, o);
  EXPECT_EQ(plan.missing.size(), 2u);
  EXPECT_NE(plan.Describe().find("Missing data"), std::string::npos);
  EXPECT_THROW_WITH(RunExperiment(plan, o), "missing", "pitts30k", "baidu");
}

}  // namespace
}  // namespace vpr
