// `vprbench vocab build` itself (the program, not the library): on a synthesised world it writes a
// c_centers.pt that `vprbench inspect` reads back as [clusters, D], the same bytes at 1 and 2 threads, and a
// missing cache gives exit code 2 with the file named.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "test_support.h"

namespace vpr {
namespace {

struct Ran {
  int code = -1;
  std::string output;  // stdout and stderr
};

Ran RunVprbench(const std::string& args) {
  const std::string cmd = std::string(VPRBENCH_BIN) + " " + args + " 2>&1";
  Ran r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path FindOne(const fs::path& dir, const std::string& contains) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(contains) != std::string::npos) return e.path();
  return {};
}

TEST(VocabCommand, BuildWritesCentresInspectReadsBackAndThreadsAgree) {
  const fs::path d = test::TempDir();
  const Ran synth = RunVprbench("synth --preset tiny --out " + (d / "world").string());
  ASSERT_EQ(synth.code, 0) << synth.output;
  const fs::path features = FindOne(d / "world", "_r_dino_");
  ASSERT_FALSE(features.empty());
  for (const char* sub : {"a", "b", "c"}) fs::create_directories(d / sub);
  const std::string common = " --features " + features.string() + " --clusters 8 --iterations 5 --seed 3";
  const Ran one = RunVprbench("vocab build" + common + " --threads 1 --out " + (d / "a" / "c_centers.pt").string());
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_NE(one.output.find("[8, 64]"), std::string::npos) << one.output;
  const Ran two = RunVprbench("vocab build" + common + " --threads 2 --out " + (d / "b" / "c_centers.pt").string());
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_EQ(ReadFile(d / "a" / "c_centers.pt"), ReadFile(d / "b" / "c_centers.pt"));
  const Ran inspect = RunVprbench("inspect " + (d / "a" / "c_centers.pt").string());
  ASSERT_EQ(inspect.code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("torch tensor: shape [8, 64]"), std::string::npos) << inspect.output;
  // Another seed gives other centres.
  const Ran other = RunVprbench("vocab build --features " + features.string() +
                                " --clusters 8 --iterations 5 --seed 4 --out " + (d / "c" / "c_centers.pt").string());
  ASSERT_EQ(other.code, 0) << other.output;
  EXPECT_NE(ReadFile(d / "a" / "c_centers.pt"), ReadFile(d / "c" / "c_centers.pt"));
}

TEST(VocabCommand, MissingCacheIsExitTwoNamingTheFile) {
  const fs::path d = test::TempDir();
  const fs::path missing = d / "nowhere_r_dino_224.h5";
  const Ran r = RunVprbench("vocab build --features " + missing.string() + " --clusters 4 --out " +
                            (d / "c_centers.pt").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(missing.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "c_centers.pt"));
}

}  // namespace
}  // namespace vpr
