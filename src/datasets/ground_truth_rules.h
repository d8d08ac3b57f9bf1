// The positive rules shared by the adapters (SPEC section 3): radius neighbours in 2-D / 3-D, UTM from VG
// file names, frame windows, and re-indexing a ground truth to the natural order of the image names.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vpr {

// Points as a flat row-major array [n, dim].
struct Points {
  int dim = 2;
  std::vector<double> xyz;
  size_t size() const { return dim > 0 ? xyz.size() / static_cast<size_t>(dim) : 0; }
  const double* at(size_t i) const { return xyz.data() + i * static_cast<size_t>(dim); }
};

// For every query point, the database points within `radius` (inclusive, squared distance <= radius^2,
// as sklearn's radius_neighbors compares), sorted ascending. A uniform grid with cell size = radius makes
// this O(nq * neighbours) instead of O(nq * ndb). radius 0 finds exact coincidences. Throws for NaN or
// infinite coordinates (naming `what` and the point index) and for a dimension mismatch.
std::vector<std::vector<int64_t>> RadiusNeighbors(const Points& db, const Points& q, double radius,
                                                  std::string_view what);

// UTM easting and northing of a VG-style name "@east@north@...": fields 1 and 2 of the name split by '@'
// (the folder part is ignored). Throws naming the image when the fields are missing or not numbers.
std::pair<double, double> VgUtm(std::string_view name);
Points VgUtmPoints(const std::vector<std::string>& names, std::string_view what);

// positives[i] = database indices i-r .. i+r clipped to [0, ndb) (SegVLAD's 17Places rule without the
// out-of-range indices, which can never match a prediction).
std::vector<std::vector<int64_t>> FrameWindow(size_t nq, size_t ndb, int64_t r);

// Natural order of `names` as a permutation: order[new] = old.
std::vector<size_t> NaturalOrder(const std::vector<std::string>& names);
// Applies the permutations to a ground truth given in the original orders: query `old_q` becomes
// inverse(q_order)[old_q], database index d becomes inverse(db_order)[d]. Result rows sorted ascending.
// Throws for indices outside [0, ndb) naming `what`, the query and the value.
std::vector<std::vector<int64_t>> Reindex(const std::vector<std::vector<int64_t>>& rows,
                                          const std::vector<size_t>& q_order, const std::vector<size_t>& db_order,
                                          std::string_view what);
template <typename T>
std::vector<T> Permute(const std::vector<T>& v, const std::vector<size_t>& order) {
  std::vector<T> out;
  out.reserve(order.size());
  for (size_t i : order) out.push_back(v[i]);
  return out;
}

// Sorts each row and checks indices are in [0, ndb) (throws naming `what`, the query and the index).
void SortAndCheck(std::vector<std::vector<int64_t>>& rows, size_t ndb, std::string_view what);

}  // namespace vpr
