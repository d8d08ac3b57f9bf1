// How the features inside each region become one descriptor (`aggregation`): the T of the factorised
// F = binarise(A^o M) T (paper eq. 2, supplementary 9.1). One Aggregator per method, chosen by name through
// MakeAggregator (like faiss's index_factory); adding one is one class in aggregator.cc around its kernel.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "aggregate/pooling.h"
#include "aggregate/soft_vlad.h"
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

// vlad-soft's two definitions (aggregate/soft_vlad.h): AnyLoc's class and NetVLAD's eq. 1.
template <>
struct EnumNames<SoftVladDefinition> {
  static constexpr std::pair<SoftVladDefinition, std::string_view> kNames[] = {{SoftVladDefinition::kAnyLoc, "anyloc"},
                                                                               {SoftVladDefinition::kNetVlad, "netvlad"}};
};
// gem over signed features (aggregate/pooling.h).
template <>
struct EnumNames<GemNegatives> {
  static constexpr std::pair<GemNegatives, std::string_view> kNames[] = {{GemNegatives::kSigned, "signed"},
                                                                         {GemNegatives::kClamp, "clamp"}};
};

struct AggregationOptions {
  Aggregation method = Aggregation::kVladHard;
  double temperature = 1.0;  // vlad-soft
  SoftVladDefinition soft_definition = SoftVladDefinition::kAnyLoc;
  double p = 3.0;            // gem: 1 = average, large p -> max
  GemNegatives gem_negatives = GemNegatives::kSigned;
  // sap on SAM segments: masks onto the grid by the paper's nearest resize (segments/grid_nearest.h) instead of
  // SegVLAD's any-pixel rule (the describer applies it; SuperSegments left without a patch are dropped).
  bool nearest_grid = false;
  bool operator==(const AggregationOptions&) const = default;
  // VLAD methods give C*D dimensions and need a vocabulary; pooling methods give D.
  bool UsesVocabulary() const { return method == Aggregation::kVladHard || method == Aggregation::kVladSoft; }
};

// The regions of one image an aggregator works on.
struct AggregateInput {
  const FeatureGrid* features = nullptr;  // [N, D] as read from the cache
  const RegionSet* regions = nullptr;     // SuperSegments on the feature grid (S x N): binarise(A^o M)
  // sap-mask: the base segments at SAM resolution and the expansion binarise(A^o) (S x S).
  const ImageMasks* masks = nullptr;
  const BoolMatrix* expansion = nullptr;
};

class Aggregator {
 public:
  virtual ~Aggregator() = default;
  virtual Aggregation method() const = 0;
  virtual int dim() const = 0;                        // descriptor size per region
  virtual bool needs_masks() const { return false; }  // sap-mask: AggregateInput::masks and expansion
  // Aggregating SelectRows(regions, rows) gives exactly those rows of the full output: row s depends only on
  // region row s, and its float64 sums add float32 values (times 0 or 1), exact in a 53-bit significand for
  // any but extreme spreads of magnitude, so the order BLAS adds them in does not matter (OpenBLAS computes an
  // odd last row with another kernel). Hard VLAD, SAP, GAP. Not soft VLAD and GeM (sums of float64 products:
  // GeM differs by up to 3e-15 on the fixture), nor sap-mask (pools pixel masks through the expansion).
  virtual bool selectable_rows() const { return false; }
  // [regions->rows(), dim()] row-major float64, each row L2-normalised (pooled rows too: the reference's
  // normalizeFeat before PCA and search); `labels` (may be null) receives the hard labels of the patches when
  // the method has them (diagnostics and tests).
  virtual std::vector<double> Aggregate(const AggregateInput& in, std::vector<int>* labels = nullptr) const = 0;
};

// vocab may be null for the pooling methods (UsesVocabulary() false). feature_dim: D (for pooling methods).
std::unique_ptr<Aggregator> MakeAggregator(const AggregationOptions& options, const Vocabulary* vocab, int feature_dim);
// Whether MakeAggregator implements `method` (Check() refuses the others before any work).
bool AggregationAvailable(Aggregation method);

}  // namespace vpr
