// Recall@K conventions the paper leaves open for the Revisited Oxford / Paris sets (issue 6, section 2.6):
//   eval.junk         : remove (default; junk images are deleted from the ranking, neither hit nor miss)
//                       | miss (junk stays in the ranking and takes a slot as a non-positive);
//   eval.easy_in_hard : for the Hard protocol, easy images either join the junk (revisitop's protocol
//                       definition, then handled by eval.junk) | count as misses (they stay in the ranking as
//                       non-positives, whatever eval.junk says).
// The paper's table 2 prints RParis6k Hard R@1 of 4.3-18.6 against Medium 94.3-98.5; with easy images removed
// as junk, Hard R@1 could not drop that far below Medium (the hard positives would move to the top), while
// easy images that outrank the hard ones and count as misses give exactly that pattern. So the recommended
// default for easy_in_hard is `miss`; the mAP / mP@k of revisitop keep the revisitop definition always.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "eval/revisitop.h"

namespace vpr {

enum class JunkRule { kRemove, kMiss };
enum class EasyInHard { kJunk, kMiss };
JunkRule ParseJunkRule(std::string_view name);        // "remove" | "miss" (ConfigError naming eval.junk)
EasyInHard ParseEasyInHard(std::string_view name);    // "junk" | "miss" (ConfigError naming eval.easy_in_hard)
std::string JunkRuleName(JunkRule r);
std::string EasyInHardName(EasyInHard e);

// The ok and junk sets R@K uses for one query: revisitop's MakeProtocol, except that for Hard with
// EasyInHard::kMiss the easy images are neither ok nor junk, and with JunkRule::kMiss junk is empty.
revisitop::ProtocolSets RecallSets(const revisitop::QueryLabels& labels, revisitop::Protocol protocol, JunkRule junk,
                                   EasyInHard easy_in_hard);

// R@K per K over the queries with a non-empty ok set (as compute_map), under the conventions above.
std::vector<double> RevisitopRecallAtK(const std::vector<std::vector<int64_t>>& rankings,
                                       const std::vector<revisitop::QueryLabels>& labels, revisitop::Protocol protocol,
                                       JunkRule junk, EasyInHard easy_in_hard, const std::vector<int>& ks,
                                       int64_t* num_evaluated = nullptr);

}  // namespace vpr
