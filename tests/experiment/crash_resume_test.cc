// Hard stops, run as the program itself on the tiny synthetic world: a sweep SIGKILLed at 50 seeded points spread
// over its whole run (after a write, or half-way through one) resumes to the uninterrupted run's results; a write
// over the file size limit (RLIMIT_FSIZE) fails with a clear error naming the file, keeps the earlier results and
// resumes once space returns; the output folder's run lock refuses a second run with its holder named; and
// --max-memory refuses a run whose estimate exceeds it before anything starts.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>
#include <map>
#include <random>
#include <set>

#include "experiment/locks.h"
#include "experiment/run_file.h"
#include "test_support.h"
#include "tiny_world.h"
#include "util/error.h"
#include "util/strings.h"

namespace vpr {
namespace {

const fs::path& World() { return test::TinyWorld("synth-tiny-crash"); }

// Three cells: SegVLAD o1 with a PCA fit, a ranking variant sharing its descriptors and PCA, and the global
// baseline; `o3: true` adds SegVLAD o3 with a second PCA fit.
fs::path SweepFile(const fs::path& dir, bool o3 = false) {
  return test::WriteTinyRunFile(dir / "sweep.yaml", "sweep", std::string(R"(  - label: SegVLAD o1
    regions: {order: 1}
  - label: SegVLAD o1 maxseg
    regions: {order: 1}
    ranking: {method: maxseg}
  - label: AnyLoc
    regions: {source: global, order: 0}
)") + (o3 ? "  - label: SegVLAD o3\n    regions: {order: 3}\n" : ""));
}

struct Exit {
  int status = 0;
  std::string log;
  bool Ok() const { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }
  int Code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
  bool Killed() const { return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL; }
};

// `vprbench run CONFIG --data-root WORLD --out OUT --threads 1 --part-bytes 2048 EXTRA...`, its output in `log`;
// `env` is set and `in_child` runs in the child before exec.
Exit Vprbench(const fs::path& config, const fs::path& out, const fs::path& log, std::vector<std::string> extra = {},
              const std::map<std::string, std::string>& env = {}, const std::function<void()>& in_child = {}) {
  std::vector<std::string> args = {VPRBENCH_BIN, "run",     config.string(), "--data-root", World().string(),
                                   "--out",      out.string(), "--threads",     "1",           "--part-bytes",
                                   "2048"};
  args.insert(args.end(), extra.begin(), extra.end());
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    if (in_child) in_child();
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(VPRBENCH_BIN, argv.data());
    ::_exit(127);
  }
  Exit e;
  ::waitpid(pid, &e.status, 0);
  std::error_code ec;
  e.log = fs::exists(log, ec) ? ReadFile(log) : "";
  return e;
}

// Files an uninterrupted run writes (every write is one atomic write of one file): the kill points' range.
size_t WrittenFiles(const fs::path& out) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(out))
    n += e.is_regular_file() && e.path().extension() != ".lock" && e.path().extension() != ".log";
  return n;
}

size_t CountTemporaries(const fs::path& out) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(out))
    n += e.path().filename().string().find(".tmp") != std::string::npos;
  return n;
}

// Results and artefacts present in `out` (not temporaries, locks or logs): after a kill, the writes done.
size_t Present(const fs::path& out) {
  std::error_code ec;
  return fs::exists(out, ec) ? WrittenFiles(out) - CountTemporaries(out) : 0;
}

// Every result a killed run left in place is already the uninterrupted run's.
void ExpectPresentResultsCorrect(const fs::path& out, const fs::path& ref) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  for (const auto& e : fs::directory_iterator(out))
    if (e.path().extension() == ".json") test::ExpectSameResult(e.path(), ref / e.path().filename());
}

// 50 kill points in 10 chains of 5: chain c kills the run at global write positions in strata c, c + 10, ..., c + 40
// of the 50 fiftieths of an uninterrupted run's writes (each resume is killed again further on), so the points
// cover the whole run. After every kill the results in place must be correct; the last resume of a chain runs to
// the end and must give the uninterrupted results, with no damaged artefact reported on the way.
TEST(CrashAnywhere, FiftySeededSigkillsEachResumeToTheUninterruptedResults) {
  const fs::path dir = test::TempDir();
  const fs::path config = SweepFile(dir), ref = dir / "ref";
  const Exit r = Vprbench(config, ref, dir / "ref.log");
  ASSERT_TRUE(r.Ok()) << r.log;
  const size_t writes = WrittenFiles(ref);
  ASSERT_GE(writes, 30u) << "the sweep should write many artefacts";
  constexpr int kChains = 10, kKills = 5, kPoints = kChains * kKills;
  std::mt19937 rng(20261220);
  int torn = 0, kills = 0;
  std::set<size_t> positions;
  for (int c = 0; c < kChains; ++c) {
    const fs::path out = dir / "out";
    fs::remove_all(out);
    std::string logs;
    for (int k = 0; k < kKills; ++k) {
      const int stratum = c + kChains * k;
      const double u = std::uniform_real_distribution<double>(0, 1)(rng);
      const auto target = 1 + static_cast<size_t>((stratum + u) * static_cast<double>(writes) / kPoints);
      const bool half = rng() % 2 == 1;
      const size_t done = Present(out);
      if (target <= done) continue;  // this stratum is already behind the chain
      const std::string fault = std::to_string(target - done) + (half ? ":torn" : "");
      SCOPED_TRACE(fmt::format("chain {}, kill {}: write {} of {} (VPRBENCH_FAULT_WRITE={})", c, k, target, writes, fault));
      const Exit killed = Vprbench(config, out, dir / "killed.log", {}, {{"VPRBENCH_FAULT_WRITE", fault}});
      ASSERT_TRUE(killed.Killed()) << killed.log;
      logs += killed.log;
      ++kills;
      torn += half;
      positions.insert(target);
      ExpectPresentResultsCorrect(out, ref);
    }
    const Exit resumed = Vprbench(config, out, dir / "resumed.log");
    ASSERT_TRUE(resumed.Ok()) << resumed.log;
    logs += resumed.log;
    // A torn write never becomes an artefact: nothing damaged is ever found.
    EXPECT_EQ(logs.find("warning: artefact"), std::string::npos) << logs;
    test::ExpectSameResults(out, ref);
  }
  EXPECT_GE(kills, 50);
  EXPECT_GE(positions.size(), std::min<size_t>(writes, 30));  // spread, not clustered
  EXPECT_LE(*positions.begin(), writes / 10);
  EXPECT_GE(*positions.rbegin(), writes - writes / 10);
  EXPECT_GT(torn, 10);
  EXPECT_LT(torn, 40);
}

TEST(DiskFull, AFailedWriteIsNamedEarlierResultsStayAndTheRunResumes) {
  const fs::path dir = test::TempDir();
  const fs::path config = SweepFile(dir, true), ref = dir / "ref", out = dir / "out";
  ASSERT_TRUE(Vprbench(config, ref, dir / "ref.log").Ok());
  // The first cell completes; later ones need files (a PCA model, matches) bigger than the limit.
  ASSERT_TRUE(Vprbench(config, out, dir / "first.log", {"--only", "SegVLAD o1"}).Ok());
  const std::string first = ReadFile(out / "segvlad_o1.json");
  const RunPlan plan = [&] {
    return PlanRunFile(test::TinyRunOptions(config, World(), ref));
  }();
  const fs::path pca = CellArtefactDirs(plan.dataset, plan.cells[3].config, plan.ctx, plan.run_options.work_dir).pca;
  const auto pkl_bytes = static_cast<rlim_t>(fs::file_size(pca / "pca.pkl"));
  const rlim_t limit = pkl_bytes / 2;
  ASSERT_GT(limit, fs::file_size(ref / "segvlad_o3.json")) << "the limit must let results through";
  const Exit full = Vprbench(config, out, dir / "full.log", {}, {}, [limit] {
    const rlimit rl{limit, limit};
    ::setrlimit(RLIMIT_FSIZE, &rl);
  });
  EXPECT_EQ(full.Code(), 2) << full.log;
  // The first file over the limit is named (the o1 ranking variant's result, written before, stays).
  const std::string prefix = "error: cannot write '";
  const size_t at = full.log.find(prefix);
  ASSERT_NE(at, std::string::npos) << full.log;
  const fs::path failed = full.log.substr(at + prefix.size(), full.log.find('\'', at + prefix.size()) - at - prefix.size());
  EXPECT_EQ(failed.string().rfind(out.string(), 0), 0u) << failed;
  EXPECT_FALSE(fs::exists(failed)) << "a half-written " << failed << " is in place";
  EXPECT_NE(full.log.find("File too large"), std::string::npos) << full.log;
  EXPECT_NE(full.log.find("run the same command again to resume"), std::string::npos) << full.log;
  EXPECT_TRUE(fs::exists(out / "segvlad_o1_maxseg.json"));
  EXPECT_EQ(ReadFile(out / "segvlad_o1.json"), first);  // earlier results intact
  EXPECT_FALSE(fs::exists(out / "segvlad_o3.json"));
  EXPECT_EQ(CountTemporaries(out), 0u);
  const Exit resumed = Vprbench(config, out, dir / "resumed.log");
  ASSERT_TRUE(resumed.Ok()) << resumed.log;
  EXPECT_NE(resumed.log.find("result exists"), std::string::npos) << resumed.log;  // o1 is not recomputed
  test::ExpectSameResults(out, ref);
}

TEST(RunLock, ASecondPlainRunIsRefusedNamingTheHolder) {
  const fs::path dir = test::TempDir();
  const fs::path config = SweepFile(dir), out = dir / "out";
  {
    const RunLock held = RunLock::Acquire(out, RunLock::Mode::kExclusive, "the test holding it");
    const Exit e = Vprbench(config, out, dir / "refused.log");
    EXPECT_EQ(e.Code(), kRunLockedExitCode) << e.log;
    char host[256] = {};
    ::gethostname(host, sizeof(host) - 1);
    for (const std::string& s : {"the output folder '" + out.string() + "' is in use by another vprbench run: pid " +
                                     std::to_string(::getpid()) + " on host " + host + " since ",
                                 std::string("(the test holding it)"), "lock file '" + RunLock::File(out).string() + "'"})
      EXPECT_NE(e.log.find(s), std::string::npos) << "lacks '" << s << "':\n" << e.log;
    EXPECT_FALSE(fs::exists(out / "segvlad_o1.json"));
    // In-process too (a second open file description conflicts with the first).
    EXPECT_THROW(RunConfigFile(test::TinyRunOptions(config, World(), out)), RunLockedError);
    // The pieces of a sharded run are refused as well: they take the lock shared.
    const Exit piece = Vprbench(config, out, dir / "piece.log", {"--shard", "1/2"});
    EXPECT_EQ(piece.Code(), kRunLockedExitCode) << piece.log;
  }
  const Exit e = Vprbench(config, out, dir / "after.log");  // released: the run goes ahead
  EXPECT_TRUE(e.Ok()) << e.log;
}

TEST(RunLock, AStaleNoteIsNotPassedOffAsTheHolder) {
  const fs::path out = test::TempDir() / "out";
  const pid_t child = ::fork();  // a pid that has ended
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);
  WriteFileAtomic(RunLock::File(out), fmt::format("pid {} on host {} since 2026-01-01T00:00:00Z (old)\n", child, host));
  const int fd = ::open(RunLock::File(out).c_str(), O_RDONLY | O_CLOEXEC);  // another program holds it
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  EXPECT_THROW_WITH(RunLock::Acquire(out, RunLock::Mode::kExclusive, "x"), "in use by a process that left no note",
                    "is from a process that has ended");
  ::close(fd);
  EXPECT_NO_THROW(RunLock::Acquire(out, RunLock::Mode::kExclusive, "x"));
}

TEST(RunLock, PiecesShareTheFolderAndAPlainRunWaitsForThem) {
  const fs::path dir = test::TempDir();
  const fs::path config = SweepFile(dir), out = dir / "out";
  const RunLock piece = RunLock::Acquire(out, RunLock::Mode::kShared, "a piece");
  const Exit plain = Vprbench(config, out, dir / "plain.log");
  EXPECT_EQ(plain.Code(), kRunLockedExitCode) << plain.log;
  EXPECT_NE(plain.log.find("in use by the --shard pieces of a sharded run"), std::string::npos) << plain.log;
  const Exit other = Vprbench(config, out, dir / "other.log", {"--shard", "2/2"});
  EXPECT_TRUE(other.Ok()) << other.log;
}

TEST(RunLock, AnExperimentFileTakesItBeforePlanning) {
  const fs::path dir = test::TempDir();
  const fs::path exp = dir / "exp.yaml", out = dir / "out";
  WriteFileAtomic(exp, "datasets: [pitts30k]\nmethods: [{name: SegVLAD}]\n");
  const RunLock held = RunLock::Acquire(out, RunLock::Mode::kExclusive, "the test");
  const Exit e = Vprbench(exp, out, dir / "exp.log", {"--stand-in"});
  EXPECT_EQ(e.Code(), kRunLockedExitCode) << e.log;
  EXPECT_NE(e.log.find("(the test)"), std::string::npos) << e.log;
  EXPECT_FALSE(fs::exists(out / "stand-in-worlds"));  // nothing planned, nothing written
}

TEST(MaxMemory, ARunThatWouldNotFitIsRefusedBeforeItStarts) {
  const fs::path dir = test::TempDir();
  const fs::path config = SweepFile(dir), out = dir / "out";
  RunFileOptions o = test::TinyRunOptions(config, World(), out);
  o.threads = 1;
  o.max_memory = 64 << 10;
  EXPECT_THROW_WITH(RunConfigFile(o), "cell 'SegVLAD o1' of '", "would need about", "more than --max-memory 64.00 KiB",
                    "not started", "describe and search", "database descriptors", "PCA fit", "training matrix");
  std::error_code ec;
  EXPECT_FALSE(fs::exists(out / "work", ec));  // nothing computed, nothing written
  EXPECT_FALSE(fs::exists(out / "segvlad_o1.json", ec));

  // The estimate's parts by hand: descriptors are rows x dim float32, as the finished run counts them.
  o.max_memory = 8ll << 30;
  const RunFileSummary s = RunConfigFile(o);
  const RunPlan plan = PlanRunFile(o);
  const MemoryEstimate m = EstimateRunMemory(plan.dataset, plan.cells[0].config, plan.ctx, plan.run_options);
  const auto& res = s.cells[0].result;
  const double db = res["segments"]["database"].get<double>(), q = res["segments"]["query"].get<double>();
  auto part = [&](const std::string& prefix) {
    for (const auto& p : m.parts)
      if (StartsWith(p.what, prefix)) return p.bytes;
    ADD_FAILURE() << "no part '" << prefix << "' in " << m.Describe();
    return -1.0;
  };
  EXPECT_EQ(part("database descriptors"), 4 * db * 16);
  EXPECT_EQ(part("query descriptors"), 4 * q * 16);
  EXPECT_EQ(part("matches"), 12 * q * 200);
  EXPECT_EQ(m.Phase("PCA fit"), 0.0);  // the fit is reused now

  // From the command line: the same refusal, exit code 2; a bad size is a usage error naming the flag.
  const Exit e = Vprbench(config, dir / "cli", dir / "cli.log", {"--max-memory", "64K"});
  EXPECT_EQ(e.Code(), 2) << e.log;
  EXPECT_NE(e.log.find("more than --max-memory 64.00 KiB"), std::string::npos) << e.log;
  const Exit bad = Vprbench(config, dir / "cli", dir / "bad.log", {"--max-memory", "8Q"});
  EXPECT_EQ(bad.Code(), 2) << bad.log;
  EXPECT_NE(bad.log.find("--max-memory '8Q'"), std::string::npos) << bad.log;
}

}  // namespace
}  // namespace vpr
