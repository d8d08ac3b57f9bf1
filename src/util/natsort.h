// Natural ordering of file names, identical to Python's natsort.natsorted with its default algorithm
// (ns.INT): runs of ASCII digits compare as unsigned integers, everything else by code point. The SegVLAD
// code orders images (os.listdir) and mask keys (masks/0..S-1) this way, and index-based ground truths
// depend on it.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vpr {

// Three-way comparison: <0, 0, >0. Keys that natsort considers equal ("01" vs "1") are ordered by their
// raw bytes so that the order is total and deterministic (Python would keep the listdir order).
int NaturalCompare(std::string_view a, std::string_view b);
inline bool NaturalLess(std::string_view a, std::string_view b) { return NaturalCompare(a, b) < 0; }
void NaturalSort(std::vector<std::string>& names);

}  // namespace vpr
