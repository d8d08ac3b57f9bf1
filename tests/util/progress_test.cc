// Progress in logs: plain lines at the interval while a stage runs (also without ticks), a final line, and
// nothing for a stage shorter than the interval.
#include "util/progress.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace vpr {
namespace {

struct LogLines {
  LogLines() {
    Progress::SetLogLines(true);
    Progress::SetLogInterval(0.05);
  }
  ~LogLines() {
    Progress::SetLogLines(false);
    Progress::SetLogInterval(30);
  }
};

TEST(Progress, LogsPlainLinesWhileAStageRuns) {
  LogLines on;
  testing::internal::CaptureStderr();
  {
    Progress p("PCA fit", 4);
    p.Tick(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // no tick for several intervals
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("progress: PCA fit: 1/4 ("), std::string::npos) << err;
  EXPECT_NE(err.find("s elapsed, "), std::string::npos) << err;
  EXPECT_NE(err.find(" left)\n"), std::string::npos) << err;
  EXPECT_NE(err.find(" done\n"), std::string::npos) << err;
  EXPECT_EQ(err.find('\r'), std::string::npos) << "no terminal redraws in logs: " << err;
}

TEST(Progress, IsSilentForAShortStage) {
  LogLines on;
  Progress::SetLogInterval(10);
  testing::internal::CaptureStderr();
  {
    Progress p("search", 2);
    p.Tick(2);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace vpr
