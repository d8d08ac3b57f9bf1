// The screen-then-recompute steps of the exact search (search/flat_index.cc), shared with the IVF index
// (search/ivf_index.h): BLAS inner products screen candidates into per-row bands (search/topk.h) with a
// rigorous rounding margin, then the survivors' distances are recomputed in the reference summation order.
// Together they make every returned distance a function of (query, database vector) alone.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "search/topk.h"

namespace vpr::detail {

// Margin of a query with squared norm qn against a database whose largest squared norm is max_yn: every true
// top-k member has a screening distance <= (k-th smallest screening distance) + margin, whatever the BLAS
// summation order or FMA use (the proof is beside the definition).
float ScreeningMargin(int dim, float qn, float max_yn);

// Buffers of ScanRow, reused across calls by one worker.
struct ScanScratch {
  std::vector<float> dist;    // one row's distances (first block of a row)
  std::vector<float> select;  // copy of `dist` for the selection
};

// Absorbs one row of an inner-product block into row `row` of `topk`: candidates (qnorm + db_norms[j] - 2 ip[j],
// id0 + j), j < nb.
void ScanRow(TopKRows& topk, int64_t row, float qnorm, const float* db_norms, const float* ip, int64_t nb, int64_t id0,
             ScanScratch& scratch);

// Replaces the distances of `cands` (ids index the rows of `db` and `db_norms`) by the reference distances to
// query x with squared norm qn (search/flat_index.h).
void RecomputeReference(const float* x, float qn, const float* db, const float* db_norms, int dim,
                        std::span<Neighbor> cands);

}  // namespace vpr::detail
