// `vprbench synth`: writes a seeded synthetic dataset in the ORIGINAL SegVLAD cache layout (SPEC 1.1-1.3):
//   DIR/out/<name>_{r,q}_masks_<sam_w>.h5, DIR/out/<name>_{r,q}_dino_<w>.h5,
//   DIR/cache/vocabulary/dinov2_vitg14/l31_value_c32/<name>/c_centers.pt,
//   DIR/gt.json, DIR/world.json, DIR/dataset.yaml (docs/dataset-yaml.md, adapter vg, root ".").
// Image names are VG style `@east@north@<name>@rNNN@.jpg` (1 px = 25 / (0.72 W) m), so the 25 m rule of the
// SF-XL / Pitts30K ground truth makes a database image a positive iff it overlaps the query by >= 28 %.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "synth/options.h"
#include "synth/world.h"
#include "util/fs.h"

namespace vpr::synth {

struct SynthPaths {
  fs::path db_masks, q_masks, db_features, q_features, vocabulary, gt_json, world_json, dataset_yaml;
};
// Where WriteSynthDataset puts each file under out_dir.
SynthPaths SynthLayout(const SynthOptions& opts, const fs::path& out_dir);

struct SynthSummary {
  SynthPaths paths;
  size_t db_images = 0, q_images = 0;
  size_t db_masks = 0, q_masks = 0;
  size_t min_masks = 0, max_masks = 0;
  double mean_masks = 0;
  size_t queries_without_positives = 0;
  size_t patches_redrawn = 0;       // label-margin redraws
  double min_label_margin = 0;      // over all written patches
  float vocab_norm_min = 0, vocab_norm_max = 0;
  size_t images_redrawn = 0;        // images whose masks were redrawn by the Delaunay screening
  size_t images_degenerate = 0;     // ... and still degenerate after the last attempt
  double seconds = 0;
};

// Generates and writes everything; deterministic in opts (any thread count). Files are written under
// temporary names and renamed into place, so an interrupted run leaves no half-written cache behind.
SynthSummary WriteSynthDataset(const SynthOptions& opts, const fs::path& out_dir);
// The same for a world built (and possibly edited) by the caller; t0 is where the reported time starts.
SynthSummary WriteSynthWorld(const World& world, const fs::path& out_dir,
                             std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now());

// The DINO-like features of one view: [grid_h * grid_w, dim], unit rows:
// normalize(prototype(entity at patch centre) + image shift + noise). With centres ([clusters, dim]) and
// label_margin > 0, the noise of patches whose best and second-best cosine to the normalised centres differ
// by less than label_margin is redrawn (at most 50 times), so hard VLAD assignment cannot flip between float
// implementations; `redrawn` counts them and `min_margin` receives the smallest final margin.
std::vector<float> ViewFeatures(const World& world, const View& view, const float* centres = nullptr,
                                size_t* redrawn = nullptr, double* min_margin = nullptr);

}  // namespace vpr::synth
