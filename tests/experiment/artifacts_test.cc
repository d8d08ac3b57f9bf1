#include "experiment/artifacts.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

TEST(DescriptorParts, WriteAndLoadWholeImages) {
  const fs::path dir = test::TempDir();
  DescriptorPartWriter w(dir, "db", 2, 0, /*part_bytes=*/16);  // 16 bytes: a part once 2 rows are pending
  const float a[] = {1, 2, 3, 4}, b[] = {5, 6};
  w.Add(a, 2);  // image 0: 2 rows
  w.FlushIfFull();  // -> part 0
  w.Add(b, 1);  // image 1: 1 row
  w.Add(nullptr, 0);  // image 2: no segments
  w.Flush();
  SplitDescriptors s;
  EXPECT_EQ(LoadDescriptorParts(dir, "db", 2, 3, &s), 3);
  EXPECT_EQ(s.data, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(s.offsets, (std::vector<int64_t>{0, 2, 3, 3}));
  EXPECT_EQ(s.ImageOfSegment(), (std::vector<int64_t>{0, 0, 1}));
  // Fewer images asked than stored in the last part: that part does not fit and is not used.
  SplitDescriptors t;
  EXPECT_EQ(LoadDescriptorParts(dir, "db", 2, 2, &t), 1);
  // A wrong dimension is not trusted.
  SplitDescriptors u;
  EXPECT_EQ(LoadDescriptorParts(dir, "db", 3, 3, &u), 0);
}

TEST(Matches, RoundTripAndShapeCheck) {
  const fs::path p = test::TempDir() / "m.bin";
  SaveMatches(p, 2, 2, {1, 2, 3, -1}, {0.5f, 1.f, 2.f, 3.4e38f});
  std::vector<int64_t> l;
  std::vector<float> d;
  ASSERT_TRUE(LoadMatches(p, 2, 2, &l, &d));
  EXPECT_EQ(l, (std::vector<int64_t>{1, 2, 3, -1}));
  EXPECT_FALSE(LoadMatches(p, 3, 2, &l, &d));
}

}  // namespace
}  // namespace vpr
