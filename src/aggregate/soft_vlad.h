// Soft-assignment VLAD over regions (supplementary 9.1 and section "HardVLAD vs (Soft) NetVLAD", table 11).
// Weights w_qk = softmax_k(T * cos(x_q, c_k)) over the C centres, x_q the L2-normalised patch feature, T the
// temperature (aggregation_options.temperature). Two definitions of cluster block k of region s:
//   kNetVlad (NetVLAD, Arandjelovic et al. eq. 1): V[s, k] = sum_{q in s} w_qk (x_q - c_k);
//   kAnyLoc  (AnyLoc's VLAD class with vlad_mode="soft", as the reference fixture dev-sap README item 4 records):
//            V[s, k] = sum_{q in s} w_qk sum_{c=1..C} (x_q - c_c) = sum_{q in s} w_qk (C x_q - sum_c c_c).
// Both are factorised as F = M T with, per cluster, T_k = diag(w_k) X (times alpha = 1 or C) minus the rank-one
// term (M w_k) b_k^T (b_k = c_k or sum_c c_c): one GEMM (S*C x N) x (N x D) per chunk of regions, in float64,
// memory O(chunk*C*N + N*D). Blocks are intra-normalised, then the row (like hard VLAD). c_k are the stored
// (un-normalised) centres; the cosine uses the normalised ones.
#pragma once

#include <string>
#include <vector>

#include "aggregate/vocabulary.h"
#include "segments/regions.h"

namespace vpr {

enum class SoftVladDefinition { kAnyLoc, kNetVlad };

struct SoftVladOptions {
  double temperature = 1.0;  // AnyLoc's class default soft_temp = 1
  SoftVladDefinition definition = SoftVladDefinition::kAnyLoc;
  void Check() const;  // ConfigError naming aggregation_options.temperature
};

// "anyloc" | "netvlad" <-> the enum (ConfigError naming aggregation_options.soft_definition).
SoftVladDefinition ParseSoftVladDefinition(const std::string& name);
std::string SoftVladDefinitionName(SoftVladDefinition d);

// Soft assignment weights [N, C] (row q sums to 1) of normalised features [N, D].
std::vector<double> SoftAssignment(const float* normalized_features, int num_patches, const Vocabulary& vocab,
                                   double temperature);

// normalized_features: [N, D] (e.g. AssignedFeatures::features or NormalizedPatchFeatures). out: [S, C*D].
void SoftVlad(const float* normalized_features, int num_patches, const Vocabulary& vocab, const RegionSet& regions,
              const SoftVladOptions& options, double* out);
std::vector<double> SoftVlad(const std::vector<float>& normalized_features, const Vocabulary& vocab,
                             const RegionSet& regions, const SoftVladOptions& options);

// The definitions above as loops over regions, patches, clusters and dimensions, for tests only.
std::vector<double> SoftVladNaive(const std::vector<float>& normalized_features, const Vocabulary& vocab,
                                  const RegionSet& regions, const SoftVladOptions& options);

}  // namespace vpr
