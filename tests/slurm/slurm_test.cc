// Against a real Slurm: local_slurm.sh starts munged, slurmctld and slurmd on loopback for each test, and stops
// them afterwards. When the daemons cannot start the test fails with their logs; it never skips.
// SubmitDryRun needs no Slurm: it reads the scripts `submit --dry-run` prints.
#include <gtest/gtest.h>

#include <chrono>
#include <regex>
#include <cstdio>
#include <cstdlib>
#include <stdlib.h>
#include <sys/wait.h>
#include <string>
#include <thread>

#include "test_support.h"
#include "util/fs.h"

namespace vpr {
namespace {

struct Shell {
  int rc = -1;
  std::string output;  // stdout and stderr
};

Shell Sh(const std::string& cmd) {
  Shell s;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return s;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) s.output.append(buf, n);
  const int status = ::pclose(p);
  s.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  return s;
}

std::string Q(const std::string& s) {
  std::string q(1, '\'');
  q.append(s);
  q.push_back('\'');
  return q;
}
std::string Quote(const fs::path& p) { return Q(p.string()); }

class SlurmCluster : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir();
    // A short folder of its own: the daemons' Unix sockets live in it (108-byte path limit).
    char tmpl[] = "/tmp/vslurm-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    cluster_ = tmpl;
    const Shell s = Sh(std::string(VPRBENCH_LOCAL_SLURM) + " start " + Quote(cluster_));
    ASSERT_EQ(s.rc, 0) << "the local Slurm did not start:\n" << s.output;
    started_ = true;
    env_ = "SLURM_CONF=" + Quote(cluster_ / "slurm.conf") + " ";
  }
  void TearDown() override {
    if (!started_) {
      std::error_code ec;
      if (!cluster_.empty()) fs::remove_all(cluster_, ec);
      return;
    }
    const Shell s = Sh(std::string(VPRBENCH_LOCAL_SLURM) + " stop " + Quote(cluster_));
    EXPECT_EQ(s.rc, 0) << s.output;
    std::error_code ec;
    fs::remove_all(cluster_, ec);
  }
  std::string Logs() const { return Sh(std::string(VPRBENCH_LOCAL_SLURM) + " logs " + Quote(cluster_)).output; }

  fs::path dir_, cluster_;
  std::string env_;
  bool started_ = false;
};

TEST_F(SlurmCluster, ArrayJobOfFourTasks) {
  WriteFileAtomic(dir_ / "array.sh", "#!/bin/sh\necho \"task $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT\" > " +
                                         (dir_ / "task-$SLURM_ARRAY_TASK_ID.txt").string() + "\n");
  const Shell s = Sh(env_ + "sbatch --wait --array=1-4 --cpus-per-task=1 --output=" + Quote(dir_ / "log-%a.out") +
                      " " + Quote(dir_ / "array.sh"));
  ASSERT_EQ(s.rc, 0) << s.output << Logs();
  for (int i = 1; i <= 4; ++i) {
    const fs::path f = dir_ / ("task-" + std::to_string(i) + ".txt");
    ASSERT_TRUE(fs::exists(f)) << f << "\n" << Logs();
    EXPECT_EQ(ReadFile(f), "task " + std::to_string(i) + " of 4\n");
  }
}


// The run flags submit takes reach every piece and the merge (the scripts `--dry-run` prints), and nothing is
// written.
TEST(SubmitDryRun, RunFlagsArePassedOnToEveryJob) {
  const fs::path dir = test::TempDir(), data = dir / "data", out = dir / "out";
  const std::string bin = VPRBENCH_BIN, demo = std::string(VPRBENCH_SOURCE_DIR) + "/experiments/demo.yaml";
  const Shell synth = Sh(bin + " -q synth --preset tiny --out " + Q(data.string()));
  ASSERT_EQ(synth.rc, 0) << synth.output;
  const std::string submit = bin + " submit " + Q(demo) + " --slurm --dry-run --array-size 2 --data-root " +
                             Q(data.string()) + " --out " + Q(out.string());
  const Shell s = Sh(submit + " --max-memory 8G --part-bytes 4096 --set ranking.segments_per_query=20");
  ASSERT_EQ(s.rc, 0) << s.output;
  for (const char* words : {"--max-memory 8589934592", "--part-bytes 4096", "--set ranking.segments_per_query=20"}) {
    size_t jobs = 0;  // the shard script and the merge script
    for (size_t p = s.output.find(words); p != std::string::npos; p = s.output.find(words, p + 1)) ++jobs;
    EXPECT_EQ(jobs, 2u) << words << " in:\n" << s.output;
  }
  EXPECT_FALSE(fs::exists(out / "slurm")) << "--dry-run wrote " << out / "slurm";
  // Without the flags the scripts do not mention them; a bad size is refused before anything is planned.
  const Shell plain = Sh(submit);
  ASSERT_EQ(plain.rc, 0) << plain.output;
  EXPECT_EQ(plain.output.find("--max-memory"), std::string::npos) << plain.output;
  const Shell bad = Sh(submit + " --max-memory 8X");
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("--max-memory '8X': expected a size such as 8G"), std::string::npos) << bad.output;
}

// Waits until Slurm no longer lists job `id` (finished, failed or cancelled), at most `seconds`.
bool WaitForJob(const std::string& env, const std::string& id, int seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < end) {
    const Shell s = Sh(env + "squeue -h -j " + id);
    if (s.rc == 0 && s.output.find_first_not_of(" \n") == std::string::npos) return true;
    // squeue forgets finished jobs after MinJobAge and then fails with "Invalid job id".
    if (s.rc != 0 && s.output.find("Invalid job id") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  return false;
}

// "merge job 12: ..." in submit's output.
std::string MergeJob(const std::string& out) {
  std::smatch m;
  static const std::regex line("(^|\n)merge job ([0-9]+):");
  return std::regex_search(out, m, line) ? m[2].str() : std::string();
}

class SlurmSubmit : public SlurmCluster {
 protected:
  void SetUp() override {
    SlurmCluster::SetUp();
    if (HasFatalFailure()) return;
    data_ = dir_ / "data";
    const Shell synth = Sh(bin_ + " -q synth --preset tiny --out " + Q(data_.string()));
    ASSERT_EQ(synth.rc, 0) << synth.output;
    const Shell local = Sh(bin_ + " -q run " + Q(demo_) + " --data-root " + Q(data_.string()) + " --out " +
                            Q((dir_ / "local").string()) + " --threads 1");
    ASSERT_EQ(local.rc, 0) << local.output;
  }
  // Submits the demo to the local Slurm and waits for its merge job; returns submit's output.
  std::string SubmitAndWait(const std::string& extra) {
    const Shell s = Sh(env_ + bin_ + " submit " + Q(demo_) + " --slurm --cpus 1 --data-root " + Q(data_.string()) +
                        " --out " + Q((dir_ / "slurm-out").string()) + " " + extra);
    EXPECT_EQ(s.rc, 0) << s.output;
    const std::string merge = MergeJob(s.output);
    EXPECT_FALSE(merge.empty()) << s.output;
    if (merge.empty()) return s.output;
    EXPECT_TRUE(WaitForJob(env_, merge, 600)) << "merge job " << merge << " still queued after 600 s\n" << Logs();
    return s.output;
  }
  std::string MergeLog() const {
    std::string all;
    for (const auto& e : fs::directory_iterator(dir_ / "slurm-out" / "slurm" / "logs"))
      if (e.path().filename().string().rfind("merge-", 0) == 0) all += ReadFile(e.path());
    return all;
  }

  const std::string bin_ = VPRBENCH_BIN;
  const std::string demo_ = std::string(VPRBENCH_SOURCE_DIR) + "/experiments/demo.yaml";
  fs::path data_;
};

TEST_F(SlurmSubmit, ArrayOfPiecesEqualsLocalRun) {
  const std::string out = SubmitAndWait("--array-size 4");
  EXPECT_NE(out.find("array job "), std::string::npos) << out;
  const fs::path res = dir_ / "slurm-out";
  ASSERT_TRUE(fs::exists(res / "report" / "table.md")) << out << MergeLog() << Logs();
  for (int i = 1; i <= 4; ++i)
    EXPECT_EQ(ReadFile(res / "slurm" / "status" / ("shard-" + std::to_string(i) + ".rc")), "0\n") << i;
  test::ExpectSameResults(res, dir_ / "local");
  // The merge found every cell computed by the pieces.
  const std::string merge = MergeLog();
  EXPECT_NE(merge.find("not recomputed"), std::string::npos) << merge;
  EXPECT_EQ(merge.find("descriptors of"), std::string::npos) << merge;

  // Submitting again: everything is current, only the merge runs.
  const std::string again = SubmitAndWait("--array-size 4");
  EXPECT_EQ(again.find("array job "), std::string::npos) << again;
  test::ExpectSameResults(res, dir_ / "local");
}

TEST_F(SlurmSubmit, FailedPieceIsListedAndResubmittingRedoesOnlyWhatIsMissing) {
  // A program wrapper that fails piece 2 of the first submission.
  const fs::path wrapper = dir_ / "flaky.sh";
  WriteFileAtomic(wrapper, "#!/bin/sh\nif [ \"$SLURM_ARRAY_TASK_ID\" = 2 ] && [ ! -e " + Q((dir_ / "failed-once").string()) +
                               " ]; then touch " + Q((dir_ / "failed-once").string()) +
                               "; echo 'injected failure' >&2; exit 7; fi\nexec " + Q(bin_) + " \"$@\"\n");
  fs::permissions(wrapper, fs::perms::owner_all);
  const std::string first = SubmitAndWait("--array-size 4 --program " + Q(wrapper.string()));
  const std::string merge = MergeLog();
  EXPECT_NE(merge.find("piece 2/4 failed with exit code 7; log: "), std::string::npos) << first << merge << Logs();
  EXPECT_NE(merge.find("injected failure"), std::string::npos) << merge;  // the tail of its log
  EXPECT_NE(merge.find("not merging"), std::string::npos) << merge;
  EXPECT_FALSE(fs::exists(dir_ / "slurm-out" / "report" / "table.md"));

  fs::remove_all(dir_ / "slurm-out" / "slurm" / "logs");
  SubmitAndWait("--array-size 4 --program " + Q(wrapper.string()));
  ASSERT_TRUE(fs::exists(dir_ / "slurm-out" / "report" / "table.md")) << MergeLog() << Logs();
  test::ExpectSameResults(dir_ / "slurm-out", dir_ / "local");
  // The second submission computed only the cells of the failed piece (2 of the demo's 6).
  std::string pieces;
  for (const auto& e : fs::directory_iterator(dir_ / "slurm-out" / "slurm" / "logs")) pieces += ReadFile(e.path());
  size_t cells = 0;
  for (size_t p = pieces.find("computing cell "); p != std::string::npos; p = pieces.find("computing cell ", p + 1)) ++cells;
  EXPECT_EQ(cells, 2u) << pieces;
}

}  // namespace
}  // namespace vpr
