// Against a real Slurm: local_slurm.sh starts munged, slurmctld and slurmd on loopback for each test, and stops
// them afterwards. When the daemons cannot start the test fails with their logs; it never skips.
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


}  // namespace
}  // namespace vpr
