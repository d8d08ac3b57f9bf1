// The precomputed global descriptors format (io/global_descriptors.h, SPEC 1.5): round trip, matching by
// name to the dataset's order, and errors naming the file, split and offending name.
#include "io/global_descriptors.h"

#include <gtest/gtest.h>

#include "io/hdf5.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

GlobalDescriptorFile Sample() {
  GlobalDescriptorFile g;
  g.method = "salad";
  g.db.dim = g.q.dim = 2;
  g.db.names = {"b.jpg", "a.jpg", "c.jpg"};
  g.db.data = {2, 2, 1, 1, 3, 3};
  g.q.names = {"q1.jpg"};
  g.q.data = {0.5f, -0.5f};
  return g;
}

TEST(GlobalDescriptors, RoundTripAndMatchByName) {
  const fs::path file = test::TempDir() / "salad.h5";
  WriteGlobalDescriptorFile(file, Sample());
  const GlobalDescriptorFile g = ReadGlobalDescriptorFile(file);
  EXPECT_EQ(g.method, "salad");
  EXPECT_EQ(g.db.names, Sample().db.names);
  EXPECT_EQ(g.db.data, Sample().db.data);
  EXPECT_EQ(g.q.data, Sample().q.data);
  const GlobalDescriptors m = MatchToImageOrder(g.db, {"a.jpg", "b.jpg", "c.jpg"}, file, "db");
  EXPECT_EQ(m.data, (std::vector<float>{1, 1, 2, 2, 3, 3}));
  EXPECT_EQ(m.names, (std::vector<std::string>{"a.jpg", "b.jpg", "c.jpg"}));
}

TEST(GlobalDescriptors, MismatchesNameTheFileSplitAndImage) {
  const fs::path file = test::TempDir() / "salad.h5";
  WriteGlobalDescriptorFile(file, Sample());
  const GlobalDescriptors db = ReadGlobalDescriptors(file, "db");
  EXPECT_THROW_WITH(MatchToImageOrder(db, {"a.jpg", "x.jpg", "c.jpg"}, file, "db"), "salad.h5", "split db",
                    "image 1 'x.jpg'");
  EXPECT_THROW_WITH(MatchToImageOrder(db, {"a.jpg", "b.jpg"}, file, "db"), "split db", "'c.jpg' (row 2)",
                    "not an image of the dataset");
  GlobalDescriptors dup = db;
  dup.names[2] = "a.jpg";
  EXPECT_THROW_WITH(MatchToImageOrder(dup, {"a.jpg", "b.jpg"}, file, "db"), "'a.jpg' is listed twice");
  // Wrong format attribute, missing split, d differing between splits.
  {
    h5::File f = h5::File::Create(file);
    f.WriteStringAttribute("/", "format", "other/2");
  }
  EXPECT_THROW_WITH(ReadGlobalDescriptors(file, "db"), "format 'other/2'", "vprbench-global/1");
  {
    h5::File f = h5::File::Create(file);
    f.WriteStringAttribute("/", "format", kGlobalDescriptorsFormat);
  }
  EXPECT_THROW_WITH(ReadGlobalDescriptors(file, "q"), "no dataset /q/descriptors");
  GlobalDescriptorFile bad = Sample();
  bad.q.dim = 1;
  bad.q.data = {1};
  WriteGlobalDescriptorFile(file, bad);
  EXPECT_THROW_WITH(ReadGlobalDescriptorFile(file), "d = 2 but query descriptors d = 1");
  bad = Sample();
  bad.db.names.pop_back();
  EXPECT_THROW(WriteGlobalDescriptorFile(file, bad), Error);
}

}  // namespace
}  // namespace vpr
