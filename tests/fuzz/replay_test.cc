// Every input kept under tests/data/fuzz/<target>/ once crashed, hung, leaked or let an unnamed error escape
// (docs/robustness.md). Each must now give a named error or a valid result through the same entry point the
// fuzzer calls.
#include <gtest/gtest.h>

#include "entries.h"
#include "test_support.h"
#include "util/fs.h"

namespace vpr {
namespace {

std::vector<fs::path> KeptInputs(const std::string& target) {
  std::vector<fs::path> files;
  const fs::path dir = test::DataDir() / "fuzz" / target;
  std::error_code ec;
  if (fs::is_directory(dir, ec))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(FuzzReplay, EveryKeptInputGivesANamedErrorOrAResult) {
  size_t replayed = 0;
  for (const auto& t : fuzz::Targets())
    for (const fs::path& f : KeptInputs(t.name)) {
      SCOPED_TRACE(t.name + ": " + f.string());
      const std::string bytes = ReadFile(f);
      EXPECT_NO_THROW(t.entry(bytes));  // the entry catches named errors only
      ++replayed;
    }
  EXPECT_GT(replayed, 0u) << "no kept inputs under " << (test::DataDir() / "fuzz").string();
}

TEST(FuzzReplay, EveryTargetHasAnEntryAndAnExtension) {
  EXPECT_EQ(fuzz::Targets().size(), 9u);
  for (const auto& t : fuzz::Targets()) {
    EXPECT_NE(t.entry, nullptr) << t.name;
    EXPECT_EQ(t.extension.front(), '.') << t.name;
    EXPECT_EQ(&fuzz::FindTarget(t.name), &t);
  }
  EXPECT_THROW(fuzz::FindTarget("nope"), std::exception);
}

}  // namespace
}  // namespace vpr
