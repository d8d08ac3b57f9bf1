// A tiny synthetic world with pictures and two results on it (SegVLAD order 1 and the AnyLoc global VLAD),
// made once per test process and shared by the viz tests.
#pragma once

#include "util/fs.h"

namespace vpr::test {

struct VizWorld {
  fs::path data;     // the synth world (dataset.yaml, images/)
  fs::path results;  // results/segvlad_o1.json, results/anyloc.json (and results/work)
  fs::path segvlad() const { return results / "segvlad_o1.json"; }
  fs::path anyloc() const { return results / "anyloc.json"; }
};
const VizWorld& TinyVizWorld();

}  // namespace vpr::test
