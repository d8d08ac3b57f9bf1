// Factorised hard-VLAD aggregation over regions (paper eq. 2-3, supplementary 9.1):
//   V[s, k] = sum over patches p in region s with label(p) = k of (f_p - c_k),
// computed per cluster as one matrix product (regions restricted to cluster k's patches) x (their residuals),
// in float64 like the reference; each V[s, k] is L2-normalised (intra-normalisation, empty cluster -> 0),
// the row is flattened cluster-major to C*D and L2-normalised again.
#pragma once

#include <vector>

#include "aggregate/vocabulary.h"
#include "segments/regions.h"

namespace vpr {

// out: [regions.rows(), C*D] row-major doubles.
void HardVlad(const AssignedFeatures& a, const RegionSet& regions, double* out);
std::vector<double> HardVlad(const AssignedFeatures& a, const RegionSet& regions);

// The naive definition (a loop over regions, patches and dimensions), for tests of the factorised form.
std::vector<double> HardVladNaive(const AssignedFeatures& a, const RegionSet& regions);

// AnyLoc's global VLAD of the whole grid (M = all ones, A = identity).
std::vector<double> GlobalVlad(const AssignedFeatures& a);

}  // namespace vpr
