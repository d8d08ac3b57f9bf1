#include "eval/recall_conventions.h"

#include "util/error.h"

namespace vpr {

JunkRule ParseJunkRule(std::string_view name) {
  if (name == "remove") return JunkRule::kRemove;
  if (name == "miss") return JunkRule::kMiss;
  ThrowConfig("eval.junk = '{}': expected remove or miss", name);
}

EasyInHard ParseEasyInHard(std::string_view name) {
  if (name == "junk") return EasyInHard::kJunk;
  if (name == "miss") return EasyInHard::kMiss;
  ThrowConfig("eval.easy_in_hard = '{}': expected junk or miss", name);
}

std::string JunkRuleName(JunkRule r) { return r == JunkRule::kRemove ? "remove" : "miss"; }
std::string EasyInHardName(EasyInHard e) { return e == EasyInHard::kJunk ? "junk" : "miss"; }

revisitop::ProtocolSets RecallSets(const revisitop::QueryLabels& labels, revisitop::Protocol protocol, JunkRule junk,
                                   EasyInHard easy_in_hard) {
  revisitop::ProtocolSets s = revisitop::MakeProtocol(labels, protocol);
  if (protocol == revisitop::Protocol::kHard && easy_in_hard == EasyInHard::kMiss) s.junk = labels.junk;
  if (junk == JunkRule::kMiss) s.junk.clear();
  return s;
}

std::vector<double> RevisitopRecallAtK(const std::vector<std::vector<int64_t>>& rankings,
                                       const std::vector<revisitop::QueryLabels>& labels, revisitop::Protocol protocol,
                                       JunkRule junk, EasyInHard easy_in_hard, const std::vector<int>& ks,
                                       int64_t* num_evaluated) {
  VPR_CHECK(rankings.size() == labels.size(), "{} rankings for {} queries", rankings.size(), labels.size());
  std::vector<std::vector<int64_t>> ok, jk;
  for (const auto& l : labels) {
    revisitop::ProtocolSets s = RecallSets(l, protocol, junk, easy_in_hard);
    ok.push_back(std::move(s.ok));
    jk.push_back(std::move(s.junk));
  }
  return revisitop::RecallAtKWithoutJunk(rankings, ok, jk, ks, num_evaluated);
}

}  // namespace vpr
