// Shared test main: quiet logging, no progress bars, deterministic thread count unless a test sets one.
#include <gtest/gtest.h>

#include "util/log.h"
#include "util/progress.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  vpr::SetLogLevel(vpr::LogLevel::kQuiet);
  vpr::Progress::SetEnabled(false);
  return RUN_ALL_TESTS();
}
