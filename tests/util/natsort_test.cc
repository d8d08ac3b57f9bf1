#include "util/natsort.h"

#include <gtest/gtest.h>

namespace vpr {
namespace {

TEST(NaturalSort, OrdersDigitRunsNumerically) {
  std::vector<std::string> v = {"10", "2", "1", "0", "11", "3"};
  NaturalSort(v);
  EXPECT_EQ(v, (std::vector<std::string>{"0", "1", "2", "3", "10", "11"}));
}

TEST(NaturalSort, MatchesNatsortOnFileNames) {
  // Expected order as printed by Python's natsort 8.0 (natsorted) for the same list: "img" < "img.jpg" in the
  // first text token, so every "img<number>..." name sorts before "img.jpg".
  std::vector<std::string> v = {"img12.jpg", "img2.jpg", "img1b.jpg", "img1a.jpg", "a.jpg", "12.jpg", "img.jpg"};
  NaturalSort(v);
  EXPECT_EQ(v, (std::vector<std::string>{"12.jpg", "a.jpg", "img1a.jpg", "img1b.jpg", "img2.jpg", "img12.jpg",
                                         "img.jpg"}));
}

TEST(NaturalSort, LeadingZerosAndHugeNumbers) {
  EXPECT_LT(NaturalCompare("a01", "a2"), 0);
  EXPECT_LT(NaturalCompare("x99999999999999999999999", "x100000000000000000000000"), 0);
  // natsort treats "01" and "1" as equal keys; we break the tie by the raw bytes.
  EXPECT_NE(NaturalCompare("01", "1"), 0);
  EXPECT_EQ(NaturalCompare("abc", "abc"), 0);
}

TEST(NaturalSort, VgNames) {
  std::vector<std::string> v = {"@00531.322@05000.000@synthdev@r021@.jpg", "@00500.000@01000.000@synthdev@r000@.jpg",
                                "@00500.000@10000.000@synthdev@r001@.jpg"};
  NaturalSort(v);
  EXPECT_EQ(v[0], "@00500.000@01000.000@synthdev@r000@.jpg");
  EXPECT_EQ(v[1], "@00500.000@10000.000@synthdev@r001@.jpg");
}

}  // namespace
}  // namespace vpr
