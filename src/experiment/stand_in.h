// Stand-in worlds (`vprbench run EXP.yaml --stand-in`): seeded synthetic worlds (src/synth) in the original
// cache layout standing in for a real dataset, read through the same kind of adapter and evaluated with the
// same protocol as the real one:
//   radius ground truths (vg, pitts30k, sfxl, msls, insideout, baidu, coordinates) -> `vg` (UTM radius);
//   index pairs (amstertime, index-pairs)  -> a paired world, `index-pairs`;
//   frame windows (17places, vpair, frame-window) -> a paired world, `frame-window` with the real window;
//   revisitop (roxford5k, rparis6k)         -> a gnd pickle (easy = first positive, hard = the others),
//                                              the real protocol, mAP;
//   ooi (baidu_ooi)                         -> vprbench-ooi/1 annotations: one box object per query image.
// Numbers on stand-ins are never reproductions: results carry "stand_in": true and reports say so.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "datasets/dataset.h"
#include "util/fs.h"

namespace vpr {

struct StandInOptions {
  fs::path dir;          // where worlds and stand-in descriptors are written (shared by experiments)
  YAML::Node synth;      // synth options (preset, seed, db, queries, dim, masks_per_image, ...); default tiny
  int threads = 0;
};

// Writes (once; reused when present) the world and the stand-in descriptor for the real descriptor `real`
// (a dataset node as an experiment names it) and returns the stand-in descriptor's path. The stand-in keeps
// the real dataset's name, so results land where real results would.
fs::path WriteStandIn(const YAML::Node& real, const DatasetContext& ctx, const StandInOptions& options);

// The stand-in family of an adapter ("radius", "pairs", "window", "revisitop", "ooi").
std::string StandInFamily(const std::string& adapter);

}  // namespace vpr
