// ROxford / RParis R@K conventions (eval/recall_conventions.h): junk removed or a miss; for Hard, easy images
// as junk or as misses. Hand-checked on one query: easy {1}, hard {2}, junk {3}, ranking 3, 1, 2, 0.
#include "eval/recall_conventions.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

using revisitop::Protocol;

std::vector<double> R(Protocol p, JunkRule j, EasyInHard e, int64_t* n = nullptr) {
  const std::vector<revisitop::QueryLabels> labels = {{{1}, {2}, {3}}, {{0}, {}, {}}};  // query 2: no hard image
  return RevisitopRecallAtK({{3, 1, 2, 0}, {0, 1}}, labels, p, j, e, {1, 2, 3}, n);
}

TEST(RevisitopRecall, JunkAndEasyConventionsHandChecked) {
  int64_t n = 0;
  // Medium: ok {1, 2}. Junk removed -> 1, 2, 0: hit at 1. Junk a miss -> 3 occupies rank 1.
  EXPECT_EQ(R(Protocol::kMedium, JunkRule::kRemove, EasyInHard::kJunk, &n), (std::vector<double>{1, 1, 1}));
  EXPECT_EQ(n, 2);
  EXPECT_EQ(R(Protocol::kMedium, JunkRule::kMiss, EasyInHard::kJunk), (std::vector<double>{0.5, 1, 1}));
  // Hard: ok {2}; the second query has no hard image and is skipped.
  EXPECT_EQ(R(Protocol::kHard, JunkRule::kRemove, EasyInHard::kJunk, &n), (std::vector<double>{1, 1, 1}));  // 2, 0
  EXPECT_EQ(n, 1);
  EXPECT_EQ(R(Protocol::kHard, JunkRule::kRemove, EasyInHard::kMiss), (std::vector<double>{0, 1, 1}));  // 1, 2, 0
  EXPECT_EQ(R(Protocol::kHard, JunkRule::kMiss, EasyInHard::kMiss), (std::vector<double>{0, 0, 1}));    // 3, 1, 2
  EXPECT_EQ(R(Protocol::kHard, JunkRule::kMiss, EasyInHard::kJunk), (std::vector<double>{0, 0, 1}));
  EXPECT_EQ(ParseJunkRule("miss"), JunkRule::kMiss);
  EXPECT_EQ(EasyInHardName(ParseEasyInHard("junk")), "junk");
  EXPECT_THROW_WITH(ParseJunkRule("keep"), "eval.junk = 'keep'");
  EXPECT_THROW_WITH(ParseEasyInHard("ok"), "eval.easy_in_hard = 'ok'");
}

}  // namespace
}  // namespace vpr
