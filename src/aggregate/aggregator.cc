#include "aggregate/aggregator.h"

#include "aggregate/sap_mask.h"
#include "aggregate/vlad.h"
#include "util/error.h"

namespace vpr {
namespace {

// The released code's hard VLAD (SPEC section 2 step 6).
class VladHardAggregator : public Aggregator {
 public:
  explicit VladHardAggregator(const Vocabulary& vocab) : vocab_(&vocab) {}
  Aggregation method() const override { return Aggregation::kVladHard; }
  bool selectable_rows() const override { return true; }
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

// Soft-assignment VLAD (supplementary table 11; aggregate/soft_vlad.h).
class VladSoftAggregator : public Aggregator {
 public:
  VladSoftAggregator(const Vocabulary& vocab, const AggregationOptions& o) : vocab_(&vocab) {
    opt_.temperature = o.temperature;
    opt_.definition = o.soft_definition;
    opt_.Check();
  }
  Aggregation method() const override { return Aggregation::kVladSoft; }
  int dim() const override { return vocab_->num_clusters * vocab_->dim; }
  std::vector<double> Aggregate(const AggregateInput& in, std::vector<int>*) const override {
    return SoftVlad(NormalizedPatchFeatures(*in.features), *vocab_, *in.regions, opt_);
  }

 private:
  const Vocabulary* vocab_;
  SoftVladOptions opt_;
};

// The pooling methods give raw pooled vectors; rows are L2-normalised here (the reference's normalizeFeat).
std::vector<double> L2Rows(std::vector<double> x, int dim) {
  if (!x.empty()) NormalizeRowsD(x.data(), static_cast<int64_t>(x.size() / dim), dim);
  return x;
}

class PoolingAggregator : public Aggregator {
 public:
  PoolingAggregator(const AggregationOptions& o, int feature_dim) : o_(o), dim_(feature_dim) {
    gem_.p = o.p;
    gem_.negatives = o.gem_negatives;
    if (o.method == Aggregation::kGem) gem_.Check();
  }
  Aggregation method() const override { return o_.method; }
  int dim() const override { return dim_; }
  bool needs_masks() const override { return o_.method == Aggregation::kSapMask; }
  bool selectable_rows() const override { return o_.method == Aggregation::kSap || o_.method == Aggregation::kGap; }
  std::vector<double> Aggregate(const AggregateInput& in, std::vector<int>*) const override {
    switch (o_.method) {
      case Aggregation::kSapMask:
        // Features upsampled to the mask resolution before averaging (table 5).
        VPR_CHECK(in.masks && in.expansion, "sap-mask needs the pixel masks of image '{}'", in.features->image);
        return L2Rows(SapMask(*in.features, *in.masks, *in.expansion), dim_);
      case Aggregation::kGap: {
        // One descriptor of the whole image for each region (the pipeline allows it with one region only).
        const std::vector<double> g = GlobalAveragePool(NormalizedPatchFeatures(*in.features), dim_);
        std::vector<double> out;
        for (int s = 0; s < in.regions->rows(); ++s) out.insert(out.end(), g.begin(), g.end());
        return L2Rows(std::move(out), dim_);
      }
      case Aggregation::kGem:
        return L2Rows(GemPool(NormalizedPatchFeatures(*in.features), dim_, *in.regions, gem_), dim_);
      default:  // sap
        return L2Rows(SegmentAveragePool(NormalizedPatchFeatures(*in.features), dim_, *in.regions), dim_);
    }
  }

 private:
  AggregationOptions o_;
  int dim_;
  GemOptions gem_;
};

}  // namespace

bool AggregationAvailable(Aggregation) { return true; }

std::unique_ptr<Aggregator> MakeAggregator(const AggregationOptions& o, const Vocabulary* vocab, int feature_dim) {
  if (o.UsesVocabulary() && !vocab) ThrowConfig("aggregation '{}' needs a vocabulary", EnumName(o.method));
  switch (o.method) {
    case Aggregation::kVladHard:
      return std::make_unique<VladHardAggregator>(*vocab);
    case Aggregation::kVladSoft:
      return std::make_unique<VladSoftAggregator>(*vocab, o);
    default:
      if (feature_dim < 1) ThrowConfig("aggregation '{}' needs the feature dimension", EnumName(o.method));
      return std::make_unique<PoolingAggregator>(o, feature_dim);
  }
}

}  // namespace vpr
