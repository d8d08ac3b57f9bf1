// Files the pipeline variants of issue 6 need beyond the SegVLAD caches, for a synthetic world (so every variant
// runs end to end without real data; `vprbench synth --variants`):
//   DIR/ooi_annotations.json  objects of interest (vprbench-ooi/1, datasets/ooi.h): per query view with
//                             positives, its largest visible place-specific object as a box in SAM pixel
//                             coordinates; positives = the query's database positives (25 m rule);
//   DIR/dataset_ooi.yaml      a descriptor (adapter ooi) over the same caches: database = the database images,
//                             one query per object;
//   DIR/global_descriptors.h5 precomputed global descriptors (vprbench-global/1, io/global_descriptors.h) of a
//                             stand-in baseline, method "synth-gap": the global average of each image's
//                             L2-normalised patch features, read back from the written feature caches.
#pragma once

#include <cstddef>

#include "synth/synth.h"
#include "synth/world.h"
#include "util/fs.h"

namespace vpr::synth {

struct SynthVariantPaths {
  fs::path ooi_annotations, ooi_dataset_yaml, global_descriptors;
};
SynthVariantPaths SynthVariantLayout(const fs::path& out_dir);

// Returns the number of objects written (queries without a visible place object or without positives get none).
size_t WriteSynthOoiAnnotations(const World& world, const fs::path& file);
void WriteSynthOoiDatasetYaml(const World& world, const SynthPaths& paths, const fs::path& out_dir);
// Needs the feature caches of `paths` (WriteSynthWorld / WriteSynthDataset first).
void WriteSynthGlobalDescriptors(const World& world, const SynthPaths& paths, const fs::path& file);

// All three under out_dir; returns their paths.
SynthVariantPaths WriteSynthVariantFiles(const World& world, const fs::path& out_dir);

}  // namespace vpr::synth
