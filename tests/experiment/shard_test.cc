// Sharded runs without a scheduler: N pieces run one after the other, or at the same time as processes, and a
// plain run afterwards (the merge) finds every result current and gives the same results as one run.
#include "experiment/shard.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "experiment/locks.h"
#include "test_support.h"
#include "tiny_world.h"

namespace vpr {
namespace {

const fs::path& SynthTiny() { return test::TinyWorld("synth-tiny-shard"); }

// Three cells: two with a fitted PCA (two PCA keys) and the global baseline (no masks, no PCA).
RunFileOptions Experiment(const fs::path& dir, const std::string& out) {
  const fs::path config = test::WriteTinyRunFile(dir / "exp.yaml", "shard", R"(  - label: SegVLAD o1
    regions: {order: 1}
  - label: SegVLAD o3
    regions: {order: 3}
  - label: AnyLoc
    regions: {source: global, order: 0}
)");
  RunFileOptions o = test::TinyRunOptions(config, SynthTiny(), dir / out);
  o.threads = 1;
  return o;
}

ShardReport RunPiece(const RunFileOptions& o, Shard s) {
  const RunPlan plan = PlanRunFile(o);
  return RunShard(RunFileShardWork(plan), s);
}

void ExpectMergeReusesEverything(const RunFileOptions& o) {
  const RunFileSummary merged = RunConfigFile(o);
  ASSERT_EQ(merged.cells.size(), 3u);
  for (const auto& c : merged.cells) EXPECT_TRUE(c.reused) << c.label << " was recomputed by the merge";
}

TEST(Shard, ParsesIOfN) {
  const Shard s = ParseShard("2/4");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 4);
  EXPECT_THROW_WITH(ParseShard("0/4"), "1 <= I <= N");
  EXPECT_THROW_WITH(ParseShard("5/4"), "1 <= I <= N");
  EXPECT_THROW_WITH(ParseShard("2"), "expected I/N");
  EXPECT_THROW_WITH(ParseShard("2/4x"), "expected I/N");
}

TEST(Shard, RangesCoverTheSplitAtGroupBoundaries) {
  for (const int64_t n : {0, 1, 7, 40, 41, 1000}) {
    for (const int count : {1, 2, 3, 4, 7}) {
      int64_t next = 0;
      for (int i = 0; i < count; ++i) {
        const ImageRange r = ShardRange(n, i, count);
        EXPECT_EQ(r.begin, next) << n << " " << i << "/" << count;
        EXPECT_LE(r.begin, r.end);
        EXPECT_TRUE(r.end == n || r.end % 4 == 0) << "range end " << r.end << " is not at a group boundary";
        next = r.end;
      }
      EXPECT_EQ(next, n);
    }
  }
  EXPECT_EQ(ShardRange(40, 1, 2).begin, 20);
}

TEST(Shard, SequentialPiecesEqualOneRun) {
  const fs::path dir = test::TempDir();
  RunConfigFile(Experiment(dir, "local"));
  const RunFileOptions o = Experiment(dir, "sharded");
  int computed = 0;
  for (int i = 1; i <= 3; ++i) {
    const ShardReport r = RunPiece(o, {i, 3});
    EXPECT_EQ(r.waited_seconds, 0.0);
    computed += r.computed;
  }
  // 2 PCA fits + 3 descriptor keys x 3 ranges + 3 cells, each computed once.
  EXPECT_EQ(computed, 2 + 9 + 3);
  // A piece run again finds its work done.
  EXPECT_EQ(RunPiece(o, {2, 3}).computed, 0);
  ExpectMergeReusesEverything(o);
  test::ExpectSameResults(dir / "sharded", dir / "local");
}

TEST(Shard, MergeComputesOnlyWhatAMissingPieceLeft) {
  const fs::path dir = test::TempDir();
  RunConfigFile(Experiment(dir, "local"));
  const RunFileOptions o = Experiment(dir, "sharded");
  // Piece 2 of 4 never runs: the pieces that need its descriptor ranges compute them, its own cells stay
  // missing, and the merge computes just those cells from the artefacts.
  for (int i : {1, 3, 4}) RunPiece(o, {i, 4});
  EXPECT_FALSE(fs::exists(dir / "sharded" / "segvlad_o3.json"));  // cell 2 belongs to piece 2
  const RunFileSummary merged = RunConfigFile(o);
  ASSERT_EQ(merged.cells.size(), 3u);
  EXPECT_TRUE(merged.cells[0].reused);
  EXPECT_FALSE(merged.cells[1].reused);
  EXPECT_TRUE(merged.cells[2].reused);
  EXPECT_EQ(merged.cells[1].result["pca"]["reused"], true);  // fitted by another piece, not by the merge
  test::ExpectSameResults(dir / "sharded", dir / "local");
}

TEST(Shard, ConcurrentProcessesEqualOneRun) {
  const fs::path dir = test::TempDir();
  RunConfigFile(Experiment(dir, "local"));
  const RunFileOptions o = Experiment(dir, "sharded");
  std::vector<pid_t> pids;
  for (int i = 1; i <= 4; ++i) {
    const std::string shard = std::to_string(i) + "/4", log = (dir / ("piece-" + std::to_string(i) + ".log")).string();
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::execl(VPRBENCH_BIN, VPRBENCH_BIN, "run", o.config.c_str(), "--data-root", o.data_root.c_str(), "--out",
              o.out.c_str(), "--threads", "1", "--shard", shard.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    pids.push_back(pid);
  }
  for (size_t i = 0; i < pids.size(); ++i) {
    int status = 0;
    ::waitpid(pids[i], &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "piece " << i + 1 << ":\n" << ReadFile(dir / ("piece-" + std::to_string(i + 1) + ".log"));
  }
  ExpectMergeReusesEverything(o);
  test::ExpectSameResults(dir / "sharded", dir / "local");
}

TEST(Shard, ForceIsRefused) {
  const fs::path dir = test::TempDir();
  RunFileOptions o = Experiment(dir, "sharded");
  o.force = true;
  EXPECT_THROW_WITH(RunPiece(o, {1, 2}), "--force");
}

TEST(FileLock, ExclusiveLocksConflictUntilReleased) {
  const fs::path f = test::TempDir() / "sub" / "a.lock";
  EXPECT_FALSE(FileLock::IsLocked(f));
  auto a = FileLock::TryAcquire(f);
  ASSERT_TRUE(a.has_value());
  EXPECT_TRUE(FileLock::IsLocked(f));
  EXPECT_FALSE(FileLock::TryAcquire(f).has_value());
  EXPECT_FALSE(FileLock::TryAcquire(f, FileLock::Mode::kShared).has_value());
  EXPECT_NE(FileLock::Holder(f).find(std::to_string(::getpid())), std::string::npos);
  a->Release();
  EXPECT_FALSE(FileLock::IsLocked(f));
  auto s1 = FileLock::TryAcquire(f, FileLock::Mode::kShared), s2 = FileLock::TryAcquire(f, FileLock::Mode::kShared);
  EXPECT_TRUE(s1.has_value() && s2.has_value());  // shared locks coexist
  EXPECT_FALSE(FileLock::TryAcquire(f).has_value());
}

}  // namespace
}  // namespace vpr
