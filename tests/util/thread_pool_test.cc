#include "util/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace vpr {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> hits(1000);
    ParallelFor(hits.size(), threads, [&](size_t i, int) { hits[i]++; });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
}

TEST(ParallelFor, PropagatesExceptions) {
  EXPECT_THROW(ParallelFor(100, 3, [](size_t i, int) { if (i == 57) throw std::runtime_error("x"); }),
               std::runtime_error);
}

TEST(OrderedParallel, ConsumesInOrderWithBoundedWindow) {
  for (int threads : {1, 2, 4}) {
    const size_t window = 3;
    std::vector<int> slots(window);
    std::vector<int> seen;
    std::atomic<int> in_flight{0}, max_in_flight{0};
    OrderedParallel(
        50, threads, window,
        [&](size_t i, int) {
          const int f = ++in_flight;
          int m = max_in_flight.load();
          while (f > m && !max_in_flight.compare_exchange_weak(m, f)) {
          }
          slots[i % window] = static_cast<int>(i) * 10;
        },
        [&](size_t i) {
          seen.push_back(slots[i % window] / 10);
          --in_flight;
        });
    ASSERT_EQ(seen.size(), 50u);
    for (int i = 0; i < 50; ++i) EXPECT_EQ(seen[i], i);
    EXPECT_LE(max_in_flight.load(), static_cast<int>(window));
  }
}

TEST(OrderedParallel, PropagatesProducerExceptions) {
  std::vector<int> slots(4);
  EXPECT_THROW(OrderedParallel(
                   20, 2, 4, [&](size_t i, int) { if (i == 7) throw std::runtime_error("boom"); }, [&](size_t) {}),
               std::runtime_error);
}

}  // namespace
}  // namespace vpr
