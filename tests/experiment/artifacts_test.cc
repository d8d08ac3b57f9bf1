#include "experiment/artifacts.h"

#include "experiment/iou_tables.h"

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

TEST(IouTableParts, RoundTripDamageAndSelection) {
  const fs::path dir = test::TempDir();
  // Image 0: regions 0 (area 4) and 1 (area 3) with 3 pixels in common (IoU 3/4); image 1: none; image 2: one.
  const IouTable t0{{4, 3}, {{0, 1, 3}}}, t1{}, t2{{5}, {}};
  SaveIouTablePart(dir, "db", 0, {t0, t1});
  SaveIouTablePart(dir, "db", 2, {t2});
  EXPECT_TRUE(fs::exists(dir / "db-extra-000000000.bin"));
  std::vector<IouTable> got;
  EXPECT_EQ(LoadIouTablesFrom(dir, "db", 0, 3, 3, &got), 3);
  EXPECT_EQ(got, (std::vector<IouTable>{t0, t1, t2}));
  got.clear();
  EXPECT_EQ(LoadIouTablesFrom(dir, "db", 0, 2, 3, &got), 2);  // the chain stops at `stop`
  got.clear();
  EXPECT_EQ(LoadIouTablesFrom(dir, "db", 0, 3, 2, &got), 2);  // a part beyond max_images is not used
  // A flipped byte breaks the checksum: the chain ends before that part.
  std::string bytes = ReadFile(dir / "db-extra-000000002.bin");
  bytes[20] ^= 1;
  WriteFileAtomic(dir / "db-extra-000000002.bin", bytes);
  got.clear();
  EXPECT_EQ(LoadIouTablesFrom(dir, "db", 0, 3, 3, &got), 2);
  // Selection: psi 0.5 drops region 1 of image 0 (IoU 0.75), psi 1 keeps all rows.
  SplitDescriptors db;
  db.dim = 1;
  const float r0[] = {10, 11}, r2[] = {12};
  db.Append(r0, 2);
  db.Append(nullptr, 0);
  db.Append(r2, 1);
  const SplitDescriptors half = SelectIouKept(db, {t0, t1, t2}, 0.5);
  EXPECT_EQ(half.data, (std::vector<float>{10, 12}));
  EXPECT_EQ(half.offsets, (std::vector<int64_t>{0, 1, 1, 2}));
  EXPECT_EQ(SelectIouKept(db, {t0, t1, t2}, 1.0).data, db.data);
  EXPECT_THROW_WITH(SelectIouKept(db, {t0, t1}, 0.5), "2 IoU tables for 3 database images");
  EXPECT_THROW_WITH(SelectIouKept(db, {t0, t2, t2}, 0.5), "database image 1 has 0 descriptor rows");
  TruncateImages(&db, 1);
  EXPECT_EQ(db.offsets, (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(db.data, (std::vector<float>{10, 11}));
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
