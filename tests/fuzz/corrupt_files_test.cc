// The corrupt HDF5 files of ../shared/corrupt-files crash libhdf5 or declare absurd shapes. vprbench must
// answer each with a named error and exit code 2, in `inspect` and in a run that uses the file as a cache.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>

#include "test_support.h"
#include "util/fs.h"

namespace vpr {
namespace {

struct Outcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Appends `s` in single quotes for sh.
void AppendQuoted(std::string& out, const std::string& s) {
  out.push_back('\'');
  for (char c : s) {
    if (c == '\'') out.append("'\\''");
    else out.push_back(c);
  }
  out.append("' ");
}

Outcome Vprbench(const std::vector<std::string>& args) {
  std::string cmd;
  AppendQuoted(cmd, VPRBENCH_BIN);
  for (const auto& a : args) AppendQuoted(cmd, a);
  cmd.append("2>&1");
  Outcome o;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return o;
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) o.output.append(buf, n);
  const int status = pclose(p);
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return o;
}

std::vector<fs::path> CorruptFiles() {
  std::vector<fs::path> files;
  const fs::path dir = test::SharedDir() / "corrupt-files";
  std::error_code ec;
  if (fs::is_directory(dir, ec))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".h5") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// A private copy, so the check's marker and stamps never depend on the shared folder's permissions.
fs::path CopyTo(const fs::path& f, const fs::path& dest) {
  fs::create_directories(dest.parent_path());
  fs::copy_file(f, dest, fs::copy_options::overwrite_existing);
  return dest;
}

TEST(CorruptFiles, InspectGivesANamedErrorAndExitCode2) {
  const auto files = CorruptFiles();
  if (files.empty()) GTEST_SKIP() << "no " << (test::SharedDir() / "corrupt-files").string();
  EXPECT_EQ(files.size(), 3u);
  const fs::path dir = test::TempDir();
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const fs::path copy = CopyTo(f, dir / f.filename());
    const Outcome o = Vprbench({"inspect", copy.string()});
    EXPECT_EQ(o.exit_code, 2) << o.output;
    EXPECT_NE(o.output.find("error: "), std::string::npos) << o.output;
    EXPECT_NE(o.output.find(copy.string()), std::string::npos) << o.output;
    EXPECT_NE(o.output.find("corrupt"), std::string::npos) << o.output;
  }
}

TEST(CorruptFiles, ARunUsingOneAsACacheGivesANamedErrorAndExitCode2) {
  const auto files = CorruptFiles();
  if (files.empty()) GTEST_SKIP() << "no " << (test::SharedDir() / "corrupt-files").string();
  const fs::path dir = test::TempDir();
  const fs::path world = dir / "world";
  const Outcome synth = Vprbench({"-q", "synth", "--preset", "tiny", "--out", world.string()});
  ASSERT_EQ(synth.exit_code, 0) << synth.output;
  const YAML::Node caches = YAML::LoadFile((world / "dataset.yaml").string())["caches"]["dinov2_vitg14"];
  const fs::path demo = fs::path(VPRBENCH_SOURCE_DIR) / "experiments" / "demo.yaml";
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const bool masks = f.filename().string().rfind("masks", 0) == 0;
    const fs::path cache = world / caches[masks ? "db_masks" : "db_features"].as<std::string>();
    const fs::path keep = cache.string() + ".good";
    fs::copy_file(cache, keep, fs::copy_options::overwrite_existing);
    CopyTo(f, cache);
    const Outcome o = Vprbench({"-q", "run", demo.string(), "--data-root", world.string(), "--out",
                                (dir / "out").string(), "--threads", "1"});
    EXPECT_EQ(o.exit_code, 2) << o.output;
    EXPECT_NE(o.output.find(cache.filename().string()), std::string::npos) << o.output;
    EXPECT_NE(o.output.find("corrupt"), std::string::npos) << o.output;
    fs::rename(keep, cache);
  }
}

}  // namespace
}  // namespace vpr
