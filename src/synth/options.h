// Options of the synthetic dataset generator (`vprbench synth`) and its presets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vpr::synth {

struct SynthOptions {
  std::string preset = "tiny";
  std::string name;   // dataset name (file prefix, VG name field); empty = "synth" + preset
  uint64_t seed = 1;  // the tiny preset uses 5 (see Preset)
  int threads = 0;    // 0 = ResolveThreads(); outputs never depend on it

  // Sizes (SPEC 1.1, 1.2): DINO input W x H -> grid (H//14) x (W//14); SAM masks at int(0.5 W) x int(0.5 H)
  // unless set.
  int width = 224, height = 168;
  int sam_width = 0, sam_height = 0;
  int dim = 64;
  // False-colour renders of the views (JPEG, DINO input size) under images/db and images/queries, named like
  // the cache keys; the dataset.yaml then names them as db_dir / q_dir. They do not change any cache.
  bool images = true;

  // Images. Places are strips seen by `db_per_place` database windows each; queries look at a random place
  // (shifted); `queries_without_positives` of them look at a place absent from the database (-1 = auto:
  // max(1, queries / 30) when queries >= 5, else 0).
  int db = 40, queries = 30;
  int db_per_place = 5;
  int queries_without_positives = -1;
  // Paired queries (stand-ins for index-based ground truths, e.g. AmsterTime pairs, 17Places frames): query
  // q is shifted from database window q (generation order, = `serial`), so queries == db is required and
  // every query has positives (queries_without_positives must be 0 or -1).
  bool paired_queries = false;

  // SAM-like masks. masks_per_image is a target mean that sets the object density (the outcome is
  // reported in world.json).
  double masks_per_image = 13;
  int min_mask_px = 12;  // smallest visible region that becomes a mask (SAM pixels)
  double p_drop = 0.07, p_part = 0.25, p_merge = 0.15, p_split_background = 0.4;
  bool edge_cases = true;       // images with 1/2/3/4 masks and a duplicate-centroid pair
  bool with_collinear = false;  // plus one database and one query image whose mask centroids are collinear

  // World and features.
  int classes = 24;            // class directions prototypes are drawn around
  int unique_classes = 3;      // unique facades / objects use only the last this-many classes (0 = any)
  int shared_objects = 12, shared_facades = 4, ground_tiles = 2;  // prototypes shared by all places
  double p_shared_object = 0.8, p_shared_facade = 0.8;
  // Places per theme: twin places draw their common content from the same half of the shared facades and
  // objects and use the same ground tile (1 = every place draws from all shared prototypes).
  int places_per_theme = 2;
  double shared_object_scale = 1.2, unique_object_scale = 0.6;  // object sizes relative to the base range
  double proto_spread = 0.6;   // |prototype - class direction| before normalisation
  double instance_spread = 0.0;  // norm of each object's / building's fixed offset from its prototype
  double sigma_image = 0.25;   // norm of the per-image photometric shift
  double sigma_patch = 0.4;    // expected norm of the per-patch noise
  // Transient objects (with shared prototypes) seen by one view only: what changes between visits. Mean
  // number per view.
  double transients_per_view = 1;
  double transient_scale = 2.0;  // their size relative to the base object size range
  double window_stride = 0.9;  // database window spacing / W
  double query_shift_min = 0.2, query_shift_max = 0.7;  // query offset from a database window / W

  // Vocabulary (SPEC 1.3): cosine k-means on database patches.
  int clusters = 32;
  int kmeans_iterations = 15;
  int vocab_sample = 10000;       // at most this many database patches
  double label_margin = 5e-4;     // redraw patch noise until top1 - top2 cosine to the centres >= this (0: off)
  int degeneracy_check_max_masks = 128;  // Delaunay-degeneracy screening only for images with <= this many masks

  int SamWidth() const { return sam_width > 0 ? sam_width : static_cast<int>(0.5 * width); }
  int SamHeight() const { return sam_height > 0 ? sam_height : static_cast<int>(0.5 * height); }
  int GridH() const { return height / 14; }
  int GridW() const { return width / 14; }
  std::string DatasetName() const { return name.empty() ? "synth" + preset : name; }
  int NumWithoutPositives() const;

  // Throws ConfigError naming the key and the value.
  void Check() const;

  // Presets: tiny (tests, `make demo`), small, pitts30k (Pitts30K's shapes). Unknown names throw.
  static SynthOptions Preset(const std::string& preset);
  static std::vector<std::string> PresetNames();
};

}  // namespace vpr::synth
