// How the features inside each region become one descriptor (`aggregation`): the T of the factorised
// F = binarise(A^o M) T (paper eq. 2, supplementary 9.1). One Aggregator per method, chosen by name through
// MakeAggregator (like faiss's index_factory); adding one is one class in aggregator.cc around its kernel.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "aggregate/vocabulary.h"
#include "io/caches.h"
#include "segments/grid.h"
#include "segments/regions.h"
#include "util/enum.h"

namespace vpr {

enum class Aggregation {
  kVladHard,  // hard-assignment VLAD (the released code, the default)
  kVladSoft,  // softmax assignment over the cosine similarities with a temperature
  kSap,       // segment average pooling on the feature grid
  kSapMask,   // SAP with the features upsampled to the mask resolution (the paper's table 5)
  kGap,       // global average pooling of the whole image (region-independent)
  kGem,       // generalised mean pooling with exponent p
};
template <>
struct EnumNames<Aggregation> {
  static constexpr std::pair<Aggregation, std::string_view> kNames[] = {
      {Aggregation::kVladHard, "vlad-hard"}, {Aggregation::kVladSoft, "vlad-soft"}, {Aggregation::kSap, "sap"},
      {Aggregation::kSapMask, "sap-mask"},   {Aggregation::kGap, "gap"},            {Aggregation::kGem, "gem"}};
};

// vlad-soft's assignment: `anyloc` softmax over cosine similarity / temperature to the normalised centres;
// `netvlad` the same over the raw centres' dot products.
enum class SoftDefinition { kAnyloc, kNetvlad };
template <>
struct EnumNames<SoftDefinition> {
  static constexpr std::pair<SoftDefinition, std::string_view> kNames[] = {{SoftDefinition::kAnyloc, "anyloc"},
                                                                           {SoftDefinition::kNetvlad, "netvlad"}};
};

struct AggregationOptions {
  Aggregation method = Aggregation::kVladHard;
  double temperature = 1.0;  // vlad-soft
  SoftDefinition soft_definition = SoftDefinition::kAnyloc;
  double p = 3.0;            // gem: 1 = average, large p -> max
  bool operator==(const AggregationOptions&) const = default;
  // VLAD methods give C*D dimensions and need a vocabulary; pooling methods give D.
  bool UsesVocabulary() const { return method == Aggregation::kVladHard || method == Aggregation::kVladSoft; }
};

// The regions of one image an aggregator works on.
struct AggregateInput {
  const FeatureGrid* features = nullptr;  // [N, D] as read from the cache
  const RegionSet* regions = nullptr;     // SuperSegments on the feature grid (S x N)
  const RegionSet* pixels = nullptr;      // the same at SAM resolution (S x sam_h*sam_w), when needs_pixels()
  const GridMapping* grid = nullptr;
};

class Aggregator {
 public:
  virtual ~Aggregator() = default;
  virtual Aggregation method() const = 0;
  virtual int dim() const = 0;                         // descriptor size per region
  virtual bool needs_pixels() const { return false; }  // sap-mask
  // [regions->rows(), dim()] row-major float64; `labels` (may be null) receives the hard labels of the
  // patches when the method has them (diagnostics and tests).
  virtual std::vector<double> Aggregate(const AggregateInput& in, std::vector<int>* labels = nullptr) const = 0;
};

// vocab may be null for the pooling methods (UsesVocabulary() false). feature_dim: D (for pooling methods).
std::unique_ptr<Aggregator> MakeAggregator(const AggregationOptions& options, const Vocabulary* vocab, int feature_dim);
// Whether MakeAggregator implements `method` (Check() refuses the others before any work).
bool AggregationAvailable(Aggregation method);

}  // namespace vpr
