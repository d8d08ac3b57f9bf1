#include "aggregate/aggregator.h"

#include "aggregate/vlad.h"
#include "util/error.h"

namespace vpr {
namespace {

// The released code's hard VLAD (SPEC section 2 step 6).
class VladHardAggregator : public Aggregator {
 public:
  explicit VladHardAggregator(const Vocabulary& vocab) : vocab_(&vocab) {}
  Aggregation method() const override { return Aggregation::kVladHard; }
  int dim() const override { return vocab_->num_clusters * vocab_->dim; }
  std::vector<double> Aggregate(const AggregateInput& in, std::vector<int>* labels) const override {
    AssignedFeatures a = AssignFeatures(*in.features, *vocab_);
    std::vector<double> out = HardVlad(a, *in.regions);
    if (labels) *labels = std::move(a.labels);
    return out;
  }

 private:
  const Vocabulary* vocab_;
};

}  // namespace

bool AggregationAvailable(Aggregation method) { return method == Aggregation::kVladHard; }

std::unique_ptr<Aggregator> MakeAggregator(const AggregationOptions& o, const Vocabulary* vocab, int feature_dim) {
  (void)feature_dim;
  if (o.UsesVocabulary() && !vocab) ThrowConfig("aggregation '{}' needs a vocabulary", EnumName(o.method));
  switch (o.method) {
    case Aggregation::kVladHard:
      return std::make_unique<VladHardAggregator>(*vocab);
    default:
      ThrowConfig("aggregation: '{}' is not available in this build", EnumName(o.method));
  }
}

}  // namespace vpr
