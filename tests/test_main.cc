// Shared test main: quiet logging, no progress bars, deterministic thread count unless a test sets one.
#include <gtest/gtest.h>

#include "test_support.h"
#include "util/log.h"
#include "util/progress.h"

namespace {
// Removes this process's temporary folder (test::ProcessTempRoot) when the tests end.
class TempCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    vpr::fs::remove_all(vpr::test::ProcessTempRoot(), ec);
  }
};
}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::AddGlobalTestEnvironment(new TempCleanup);
  vpr::SetLogLevel(vpr::LogLevel::kQuiet);
  vpr::Progress::SetEnabled(false);
  return RUN_ALL_TESTS();
}
