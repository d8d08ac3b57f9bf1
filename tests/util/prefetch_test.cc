#include "util/prefetch.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "util/thread_pool.h"

namespace vpr {
namespace {

// Items are their index as a string; read counts what the reader holds beyond what was taken.
struct Counting {
  std::atomic<int> read{0}, taken{0}, most_ahead{0};
  std::string Read(size_t i) {
    const int ahead = ++read - taken;
    for (int m = most_ahead; ahead > m && !most_ahead.compare_exchange_weak(m, ahead);) {
    }
    return std::to_string(i);
  }
};

TEST(Prefetcher, HandsOverEveryItemInOrderWithBoundedReadAhead) {
  for (int threads : {1, 2, 4}) {
    Counting c;
    std::vector<std::string> got(200);
    {
      Prefetcher<std::string> p(got.size(), 4, size_t{1} << 30, [&](size_t i) { return c.Read(i); },
                                [](const std::string&) { return size_t{1}; });
      // Consumers claim items in index order and take them from several threads.
      ParallelFor(got.size(), threads, [&](size_t i, int) {
        got[i] = p.Take(i);
        ++c.taken;
      });
    }
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], std::to_string(i)) << threads << " threads";
    EXPECT_EQ(c.read.load(), 200);
    // At most 4 read and untaken, plus the one being read, plus one per consumer between its Take and its count.
    EXPECT_LE(c.most_ahead.load(), 5 + threads) << threads << " threads";
  }
}

TEST(Prefetcher, TheByteBudgetBoundsReadAheadBeyondTheFirstItem) {
  Counting c;
  Prefetcher<std::string> p(
      50, 100, 3, [&](size_t i) { return c.Read(i); }, [](const std::string&) { return size_t{2}; });
  for (size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(p.Take(i), std::to_string(i));
    ++c.taken;
  }
  // Two items of 2 bytes reach the budget of 3, plus the one being read, plus the consumer's count lag.
  EXPECT_LE(c.most_ahead.load(), 4);
}

TEST(Prefetcher, AReadErrorReachesTheTakerOfThatItemAndEveryLaterOne) {
  Prefetcher<int> p(10, 2, 100, [](size_t i) {
    if (i == 5) throw std::runtime_error("image 5 is corrupt");
    return static_cast<int>(i);
  }, [](const int&) { return size_t{1}; });
  for (int i = 0; i < 5; ++i) EXPECT_EQ(p.Take(i), i);
  for (size_t i : {5, 7})
    try {
      p.Take(i);
      ADD_FAILURE() << "no error for item " << i;
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "image 5 is corrupt");
    }
}

TEST(Prefetcher, DroppedItemsAreSkippedAndUntakenOnesDoNotBlockShutdown) {
  std::atomic<int> reads{0};
  {
    Prefetcher<int> p(1000, 2, 100, [&](size_t i) {
      ++reads;
      return static_cast<int>(i);
    }, [](const int&) { return size_t{1}; });
    EXPECT_EQ(p.Take(0), 0);
    p.Drop(1);
    p.Drop(2);
    EXPECT_EQ(p.Take(3), 3);
    // Items 4 onwards are never taken: the destructor stops the reader, which waits for room.
  }
  EXPECT_LT(reads.load(), 10);
}

TEST(Prefetcher, ConsumersThatFailStopTheReaderCleanly) {
  Prefetcher<int> p(100, 3, 100, [](size_t i) { return static_cast<int>(i); }, [](const int&) { return size_t{1}; });
  EXPECT_THROW(ParallelFor(100, 2, [&](size_t i, int) {
                 if (p.Take(i) == 10) throw std::runtime_error("describing failed");
               }),
               std::runtime_error);
}

}  // namespace
}  // namespace vpr
