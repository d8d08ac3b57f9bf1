// util/memory.h: the /proc/self/status reader the benchmarks print peak RSS with.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "util/memory.h"

namespace vpr {
namespace {

TEST(ProcessStatus, PeakCoversTheCurrentSetAndTouchedMemory) {
  const double before = ProcessStatusGiB("VmHWM:");
  std::vector<char> block(size_t{256} << 20);
  std::memset(block.data(), 1, block.size());  // touched, so resident
  const double rss = ProcessStatusGiB("VmRSS:"), peak = ProcessStatusGiB("VmHWM:");
  EXPECT_GT(rss, 0.0);
  EXPECT_GE(peak, rss);
  EXPECT_GE(peak, 0.24);  // the 0.25 GiB block was resident at least once
  EXPECT_GE(peak, before);
  EXPECT_EQ(block[block.size() / 2], 1);
  EXPECT_EQ(ProcessStatusGiB("NoSuchKey:"), -1);
}

}  // namespace
}  // namespace vpr
