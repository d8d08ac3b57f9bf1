// Reading ground-truth values out of restricted-unpickler values (pickles and object .npy files): lists of
// database references (indices or image names), per-query rows, and coordinate tables.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/ground_truth_rules.h"
#include "io/pickle.h"

namespace vpr {

// A reference to an image: an index (in the natural order of its list) or a name.
struct ImageRef {
  bool is_name = false;
  int64_t index = 0;
  std::string name;
};

// An int, integral float, bool, str, bytes or 0-d array as a reference; nullopt for anything else.
std::optional<ImageRef> ScalarRef(const py::Value& v);
// A sequence (list, tuple, 1-D array of numbers / strings / objects) or a scalar as references.
std::vector<ImageRef> RefsOf(const py::Value& v, std::string_view what);
// The top-level rows of a value: list / tuple items, the elements of a 1-D array, or for a 2-D array
// (object, numeric or string) one tuple per row.
std::vector<py::ValuePtr> TopRows(const py::Value& v, std::string_view what);
bool IsSequenceValue(const py::Value& v);
// Coordinates: a numeric array [n, >= dims] or a sequence of n sequences of >= dims numbers; the first
// `dims` columns are used.
Points PointsOf(const py::Value& v, int dims, std::string_view what);
// Every column of an [n, k] array or list of equal-length rows (k >= 1), as sklearn's NearestNeighbors uses
// them; throws naming `what` and the row for rows of different lengths.
Points PointsOfAllColumns(const py::Value& v, std::string_view what);

}  // namespace vpr
