#include "eval/recall.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

TEST(Recall, HandChecked) {
  // q0: first positive at rank 1; q1: at rank 0; q2: none in the list; q3: no positives at all.
  const std::vector<std::vector<int64_t>> pred = {{5, 7, 9}, {3, 4, 5}, {1, 2, 6}, {0, 1, 2}};
  const std::vector<std::vector<int64_t>> pos = {{7, 9}, {3}, {8}, {}};
  RecallOptions o;
  o.ks = {1, 2, 3};
  const RecallResult skip = ComputeRecall(pred, pos, o);
  EXPECT_EQ(skip.denominator, 3);
  EXPECT_EQ(skip.queries_without_positives, 1);
  EXPECT_DOUBLE_EQ(skip.recall[0], 1.0 / 3);
  EXPECT_DOUBLE_EQ(skip.recall[1], 2.0 / 3);
  EXPECT_DOUBLE_EQ(skip.recall[2], 2.0 / 3);
  EXPECT_EQ(skip.first_hit, (std::vector<int>{1, 0, -1, -2}));
  o.queries_without_positives = "all";
  const RecallResult all = ComputeRecall(pred, pos, o);
  EXPECT_EQ(all.denominator, 4);
  EXPECT_DOUBLE_EQ(all.recall[1], 0.5);
}

TEST(Recall, ShortPredictionListsAndErrors) {
  RecallOptions o;
  o.ks = {1, 10};
  const RecallResult r = ComputeRecall({{}, {2}}, {{1}, {2}}, o);  // an empty ranking is a miss
  EXPECT_DOUBLE_EQ(r.recall[0], 0.5);
  EXPECT_DOUBLE_EQ(r.recall[1], 0.5);
  EXPECT_THROW_WITH(ComputeRecall({{1}}, {{1}, {2}}, o), "1 queries", "2 queries");
  o.queries_without_positives = "some";
  EXPECT_THROW_WITH(o.Check(), "queries_without_positives", "some");
}

}  // namespace
}  // namespace vpr
